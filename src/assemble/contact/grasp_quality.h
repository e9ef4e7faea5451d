#pragma once

#include <Eigen/Core>
#include <vector>

namespace assemble::contact {

/// A wrench [force; torque / L] with the torque divided by a characteristic length L of the part,
/// so that both halves are forces and the metric below does not depend on the part's scale.
using Wrench = Eigen::Matrix<double, 6, 1>;

/// One contact of a grasp: where it is and the unit direction of the normal force it applies to
/// the part (into the part, i.e. minus the outward surface normal). Any frame, the same for all.
struct GraspContact {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d inward_normal = Eigen::Vector3d::UnitZ();
};

/// The friction model of a grasp's contacts.
struct FrictionModel {
  double mu = 0.2;  ///< Coulomb friction coefficient (tangential ≤ μ · normal)
  double torsional_coefficient =
      0;               ///< soft finger: |torque about the normal| ≤ γ · normal (a length)
  int cone_edges = 8;  ///< edges of the pyramid that approximates each friction cone
};

/// The primitive wrenches of one soft-finger contact with unit normal force: the `cone_edges`
/// edges f_j = u + μ (cos θ_j t₁ + sin θ_j t₂) of an inscribed friction pyramid with their torques
/// (p − c) × f_j, and the two torsional generators (u, (p − c) × u ± γ u). Their convex hull is an
/// inner approximation of the linearised soft-finger limit surface f_t²/μ² + τ_n²/γ² ≤ f_n²
/// (with γ = 0 the two extra wrenches coincide: a hard point contact). Torques are about `center`
/// (the centre of mass) and divided by `characteristic_length`.
std::vector<Wrench> SoftFingerWrenches(const GraspContact& contact, const FrictionModel& friction,
                                       const Eigen::Vector3d& center, double characteristic_length);

/// The Ferrari–Canny ε metric (C. Ferrari and J. Canny, "Planning optimal grasps", ICRA 1992):
/// the radius of the largest origin-centred ball inside the convex hull of the contacts'
/// primitive wrenches (their "Q1" / L1 form: the hull of the union, i.e. a unit total normal
/// force). The hull is computed in 6-D with Qhull; ε is the smallest facet distance from the
/// origin when the origin is strictly inside, and 0 when it is outside or on the boundary or the
/// wrenches do not span 6-D (the grasp is not force closure).
double FerrariCannyEpsilon(const std::vector<Wrench>& wrenches);

/// An upper bound of FerrariCannyEpsilon(wrenches) at a few percent of its cost: the radius of the
/// largest origin-centred disc inside the projection of the wrenches' hull onto each plane spanned
/// by two of the three principal directions of least second moment about the origin (a ball of
/// radius ε inside the hull projects onto a disc of radius ε inside every projection), the least
/// of the three, plus a relative 1e-9 and an absolute 1e-12 for roundoff. 1e-12 when the origin
/// is outside a projection or a projection is flat (then ε is 0 up to roundoff). On the shared
/// assemblies' antipodal pairs it ranks well enough that settling the best 20 pairs by exact ε
/// takes 22–38 of their 274–350 exact values.
double FerrariCannyUpperBound(const std::vector<Wrench>& wrenches);

/// Two unit vectors t₁, t₂ with (t₁, t₂, u) a right-handed orthonormal frame, for unit `u`. A fixed
/// function of u (used to spread cone edges and approach directions about an axis).
void OrthonormalTangents(const Eigen::Vector3d& u, Eigen::Vector3d* t1, Eigen::Vector3d* t2);

/// ε of a grasp: the soft-finger wrenches of every contact, then FerrariCannyEpsilon.
double GraspEpsilon(const std::vector<GraspContact>& contacts, const FrictionModel& friction,
                    const Eigen::Vector3d& center, double characteristic_length);
/// The soft-finger wrenches of every contact (SoftFingerWrenches, concatenated).
std::vector<Wrench> GraspWrenches(const std::vector<GraspContact>& contacts,
                                  const FrictionModel& friction, const Eigen::Vector3d& center,
                                  double characteristic_length);

}  // namespace assemble::contact
