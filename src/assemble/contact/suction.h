#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "assemble/geometry/assembly.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/sdf.h"
#include "assemble/geometry/triangle_mesh.h"

/// The vacuum suction cup: its geometry, the seal test on a part's surface and the holding test
/// of a part's weight. The holding model is a ring contact at the cup's lip (the model of
/// Mahler et al., "Dex-Net 3.0", ICRA 2018, reduced to its limit surface): the vacuum presses the
/// lip onto the surface with force F_v; a load pulling the part off the cup (N along the outward
/// normal), tilting it (moment M_t about an axis in the lip's plane) or sliding and twisting it
/// (tangential force T, moment M_n about the normal) is held while
///     N + 2 M_t / r <= F_v                (no part of the lip lifts off: the seal holds), and
///     N + T / μ + M_n / (μ r) <= F_v      (the lip does not slide: friction on the ring),
/// with every load multiplied by the safety factor. The lip load per length of a ring of radius
/// r under N and M_t is (F_v − N) / (2π r) − M_t cos θ / (π r²), which stays positive exactly
/// under the first condition; the second bounds the ring's friction limit surface by its
/// tangent planes, which is conservative.
namespace assemble::contact {

/// Default suction-cup lengths as fractions of the reference length (the assembly diagonal D),
/// like the gripper's: a bellows cup of 5 % of D radius on a stem.
inline constexpr double kDefaultCupRadius = 0.05;     ///< lip radius r
inline constexpr double kDefaultCupHeight = 0.02;     ///< cup body, lip to stem
inline constexpr double kDefaultStemRadius = 0.006;   ///< stem (vacuum line and arm)
inline constexpr double kDefaultStemLength = 0.2;     ///< cup to flange
inline constexpr double kDefaultFlangeRadius = 0.03;  ///< wrist flange at the stem's end
inline constexpr double kDefaultFlangeThickness = 0.02;
/// Default compliance: the lip follows the surface this far out of its plane, as a fraction of r.
inline constexpr double kDefaultCupCompliance = 0.1;
/// The default cell's second, smaller cup (fraction of D), for parts too small for the first.
inline constexpr double kDefaultSmallCupRadius = 0.02;

/// What the user may set about the suction cup. Lengths in the assembly's units (unset ones are
/// the k* fractions above times the reference length); forces in newtons, pressure in pascals.
struct SuctionParams {
  std::optional<double> cup_radius;
  /// With cup_radius unset: the radius as a fraction of the reference length (default
  /// kDefaultCupRadius).
  std::optional<double> relative_radius;
  std::optional<double> cup_height;
  /// How far out of the lip's plane the surface under the lip may lie and still seal (the
  /// bellows' give); default kDefaultCupCompliance × cup_radius.
  std::optional<double> compliance;
  std::optional<double> stem_radius;
  std::optional<double> stem_length;
  std::optional<double> flange_radius;
  std::optional<double> flange_thickness;
  double vacuum_pressure = 60000;     ///< Pa below ambient (a typical ejector's 0.6 bar)
  std::optional<double> rated_force;  ///< N; when set, F_v instead of pressure × lip area
  double mu = 0.5;                    ///< lip–part friction (rubber on a dry surface)
  double safety_factor = 2;           ///< loads are multiplied by this (≥ 1)
  bool operator==(const SuctionParams&) const = default;
};

/// The default cell's cups: one of kDefaultCupRadius and one of kDefaultSmallCupRadius (as
/// fractions of the reference length: `cup_radius` unset and `relative_radius` set).
std::vector<SuctionParams> DefaultSuctionCups();

/// A suction cup with every value resolved: lengths in assembly units, F_v in newtons.
/// Geometry (SuctionSolids), in the cup frame C: origin at the contact, z the approach (into the
/// part, −the surface normal); the cup body is a cylinder of cup_radius from
/// compliance + standoff to compliance + standoff + cup_height behind the contact (−z), then the
/// stem, then the flange.
struct SuctionCup {
  double cup_radius = 0;
  double cup_height = 0;
  double compliance = 0;
  double stem_radius = 0;
  double stem_length = 0;
  double flange_radius = 0;
  double flange_thickness = 0;
  double standoff = 0;      ///< gap kept between the cup body and the surface in checks
  double vacuum_force = 0;  ///< F_v, N
  double mu = 0.5;
  double safety_factor = 2;
  bool operator==(const SuctionCup&) const = default;
  /// Distance from the contact to the far face of the flange.
  double reach() const {
    return compliance + standoff + cup_height + stem_length + flange_thickness;
  }
};

/// Resolves defaults against `reference_length` (> 0) and `metres_per_unit` (> 0, to turn the
/// lip area into m² for pressure × area) and checks the result: lengths positive, compliance
/// below the cup radius, stem no wider than the cup, F_v > 0, μ ≥ 0, safety factor ≥ 1. Throws
/// InputError naming the field and value; `standoff` is the gripper's.
SuctionCup ResolveSuctionCup(const SuctionParams& params, double reference_length,
                             double metres_per_unit, double standoff);

/// Metres per length unit of an assembly. Known units are exact; for `kUnknown` the size decides:
/// a diagonal under 10 reads as metres, else as millimetres (an object of over ten metres is rarer
/// than one of over ten millimetres). Weights and suction forces depend on it; give the units
/// (`--units`) to be exact.
double MetresPerUnit(geometry::Units units, double diagonal);

/// The cup frame for a contact at `p_P` with outward normal `n_P` (part frame): origin at the
/// point, z = −n (the approach), x and y OrthonormalTangents of the normal.
Eigen::Isometry3d SuctionFrame(const Eigen::Vector3d& p_P, const Eigen::Vector3d& n_P);

/// One cylindrical solid of the cup: `radius`, `length` along its z, centred at X_CS (cup frame).
struct CupCylinder {
  Eigen::Isometry3d X_CS = Eigen::Isometry3d::Identity();
  double radius = 0;
  double length = 0;
};
/// The cup body, the stem and the flange, in the cup frame.
std::vector<CupCylinder> SuctionSolids(const SuctionCup& cup);
/// SuctionSolids as one mesh (three closed cylinders of `segments` sides), in the frame X_PC
/// places the cup frame in (the part frame for X_PC = the cup's pose on the part).
geometry::TriangleMesh SuctionMesh(const Eigen::Isometry3d& X_PC, const SuctionCup& cup,
                                   int segments = 24);

/// The points at which the seal is tested, in the cup frame's xy plane (z = 0): the lip circle
/// and a square grid over the disc, both at a spacing of at most twice the compliance (and at
/// least r / 12), so that a hole or an edge wider than about 2.5 compliances under the cup meets
/// a test point.
std::vector<Eigen::Vector2d> SealTestPoints(const SuctionCup& cup);

/// The seal test at one contact: every SealTestPoints point, placed on the contact's tangent
/// plane (X_PC's xy plane), is within `compliance` of the part's surface: |φ| on the part's signed
/// distance field, read inside the field's band (a fast test, accurate to a fraction of a voxel).
/// `worst` gets the largest |φ| (infinity outside the band).
bool Seals(const geometry::SignedDistanceField::Query& sdf, const Eigen::Isometry3d& X_PC,
           const std::vector<Eigen::Vector2d>& test_points, double compliance,
           double* worst = nullptr);
/// The same test on the exact distance to the mesh (FCL): the definition of a seal. Without
/// `worst`, each point's test is geometry::SurfaceWithin (a sphere of the compliance's radius
/// meets the surface), which answers the same and stops at the first point that fails.
bool SealsOnMesh(const geometry::CollisionMesh& mesh, const Eigen::Isometry3d& X_PC,
                 const std::vector<Eigen::Vector2d>& test_points, double compliance,
                 double* worst = nullptr);

/// The loads of a held part: mass (kg), centre of mass (part frame, assembly units),
/// metres_per_unit, and the load factor applied to g = 9.81 m/s² (1 + the largest acceleration
/// of the motion over g).
struct HeldLoad {
  double mass_kg = 0;
  Eigen::Vector3d center_of_mass_P = Eigen::Vector3d::Zero();
  double metres_per_unit = 1;
  double load_factor = 1.5;
};

/// The cup's utilisation for a contact (X_PC) under the weight pulling along `gravity_P` (a unit
/// vector in the part frame): the larger of the two sides of the ring model's conditions (see
/// the namespace comment), safety factor included, over F_v. At most 1: the cup holds.
double SuctionUtilisation(const SuctionCup& cup, const Eigen::Isometry3d& X_PC,
                          const HeldLoad& load, const Eigen::Vector3d& gravity_P);

}  // namespace assemble::contact
