#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "assemble/contact/grasp_quality.h"

namespace assemble::contact {

/// The wrench a motion needs, from its first segment (the first pose that differs from the
/// start). With v the centre of mass's displacement and ω the rotation vector of that segment
/// (both in the part frame at the start pose), the quasi-static push that moves an overdamped
/// body along the twist (v, ω) is W = (m v, I ω) (m the mass, I the inertia about the centre of
/// mass: the same model as physics::SimulatePush, whose pushes are f = m e_j). Returned scaled
/// like a grasp wrench, [F; τ / L], and normalised to magnitude m, so a pure translation needs a
/// force of about m. nullopt when the motion does not move the part.
std::optional<Wrench> RequiredWrench(const std::vector<Eigen::Isometry3d>& motion_W, double mass,
                                     const Eigen::Vector3d& center_of_mass_P,
                                     const Eigen::Matrix3d& inertia_P,
                                     double characteristic_length);

/// The answer to the push problem at one contact.
struct PushSolution {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< F_c on the part (the frame of the inputs)
  double residual = 1;       ///< ‖G F_c − W‖ / ‖W‖ (scaled wrenches)
  bool closed_form = false;  ///< the unconstrained optimum was inside the cone (exact, no solver)
};

/// The paper's problem (1) for one contact c: minimise ‖F_c‖ subject to F_c in the friction cone
/// at c (F_t² ≤ μ² F_n², pushing inward along `inward_normal`) and G(c) F_c = W, where
/// G(c) F = [F; (c − com) × F / L]. One contact spans only a 3-D family of wrenches, so W is
/// generally out of reach; this solves the relaxation
///     minimise ‖G F − W‖² + λ ‖F‖²   subject to F in the cone,
/// with a small λ (`regularization`, relative to the scale of W) that picks the least force among
/// near-equal fits, as (1) asks. When the unconstrained minimiser (a 3 × 3 linear solve) lies in
/// the cone it is the answer (closed form); otherwise NLopt's SLSQP solves the smooth form
/// (F_t² − μ² F_n² ≤ 0, F_n ≥ 0) from the cone projection of that point, and the result is
/// projected onto the cone (closed form) to remove any roundoff outside it.
/// `offset` is c − com; all vectors in one frame.
PushSolution SolvePushForce(const Eigen::Vector3d& offset, const Eigen::Vector3d& inward_normal,
                            const Wrench& target, double mu, double characteristic_length,
                            double regularization);

/// The Euclidean projection of `force` onto the friction cone {‖F_t‖ ≤ μ F_n} about the unit
/// `inward_normal` (closed form).
Eigen::Vector3d ProjectOntoFrictionCone(const Eigen::Vector3d& force,
                                        const Eigen::Vector3d& inward_normal, double mu);

}  // namespace assemble::contact
