#include "assemble/contact/suction.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "assemble/common/error.h"
#include "assemble/contact/grasp_quality.h"
#include "assemble/geometry/primitives.h"

namespace assemble::contact {

namespace {

constexpr double kGravity = 9.81;  // m/s²

void RequirePositive(double value, const char* name) {
  if (!(value > 0) || !std::isfinite(value)) {
    throw InputError(fmt::format("suction cup: {} must be a positive number, got {}", name, value));
  }
}

}  // namespace

SuctionCup ResolveSuctionCup(const SuctionParams& params, double reference_length,
                             double metres_per_unit, double standoff) {
  ASSEMBLE_THROW_UNLESS(reference_length > 0 && std::isfinite(reference_length),
                        "suction reference length must be positive, got {}", reference_length);
  ASSEMBLE_THROW_UNLESS(metres_per_unit > 0 && std::isfinite(metres_per_unit),
                        "metres per unit must be positive, got {}", metres_per_unit);
  const double d = reference_length;
  SuctionCup c;
  c.cup_radius = params.cup_radius.value_or(params.relative_radius.value_or(kDefaultCupRadius) * d);
  c.cup_height = params.cup_height.value_or(kDefaultCupHeight * d);
  c.compliance = params.compliance.value_or(kDefaultCupCompliance * c.cup_radius);
  c.stem_radius = params.stem_radius.value_or(kDefaultStemRadius * d);
  c.stem_length = params.stem_length.value_or(kDefaultStemLength * d);
  c.flange_radius = params.flange_radius.value_or(kDefaultFlangeRadius * d);
  c.flange_thickness = params.flange_thickness.value_or(kDefaultFlangeThickness * d);
  c.standoff = standoff;
  c.mu = params.mu;
  c.safety_factor = params.safety_factor;
  RequirePositive(c.cup_radius, "cup_radius");
  RequirePositive(c.cup_height, "cup_height");
  RequirePositive(c.compliance, "compliance");
  RequirePositive(c.stem_radius, "stem_radius");
  RequirePositive(c.stem_length, "stem_length");
  RequirePositive(c.flange_radius, "flange_radius");
  RequirePositive(c.flange_thickness, "flange_thickness");
  RequirePositive(c.standoff, "standoff");
  if (!(c.compliance < c.cup_radius)) {
    throw InputError(fmt::format("suction cup: compliance {} must be below cup_radius {}",
                                 c.compliance, c.cup_radius));
  }
  if (c.stem_radius > c.cup_radius) {
    throw InputError(fmt::format("suction cup: stem_radius {} must not exceed cup_radius {}",
                                 c.stem_radius, c.cup_radius));
  }
  if (params.rated_force) {
    RequirePositive(*params.rated_force, "rated_force");
    c.vacuum_force = *params.rated_force;
  } else {
    RequirePositive(params.vacuum_pressure, "vacuum_pressure");
    const double r_m = c.cup_radius * metres_per_unit;
    c.vacuum_force = params.vacuum_pressure * std::numbers::pi * r_m * r_m;
  }
  if (!(c.mu >= 0) || !std::isfinite(c.mu)) {
    throw InputError(fmt::format("suction cup: mu must be a finite number >= 0, got {}", c.mu));
  }
  if (!(c.safety_factor >= 1) || !std::isfinite(c.safety_factor)) {
    throw InputError(
        fmt::format("suction cup: safety_factor must be a number >= 1, got {}", c.safety_factor));
  }
  return c;
}

std::vector<SuctionParams> DefaultSuctionCups() {
  SuctionParams large, small;
  large.relative_radius = kDefaultCupRadius;
  small.relative_radius = kDefaultSmallCupRadius;
  return {large, small};
}

double MetresPerUnit(geometry::Units units, double diagonal) {
  switch (units) {
    case geometry::Units::kMeter:
      return 1;
    case geometry::Units::kCentimeter:
      return 0.01;
    case geometry::Units::kMillimeter:
      return 0.001;
    case geometry::Units::kUnknown:
      break;
  }
  return diagonal < 10 ? 1.0 : 0.001;
}

Eigen::Isometry3d SuctionFrame(const Eigen::Vector3d& p_P, const Eigen::Vector3d& n_P) {
  const Eigen::Vector3d z = -n_P.normalized();
  Eigen::Vector3d x, y;
  OrthonormalTangents(z, &x, &y);
  Eigen::Isometry3d X_PC = Eigen::Isometry3d::Identity();
  X_PC.linear().col(0) = x;
  X_PC.linear().col(1) = y;
  X_PC.linear().col(2) = z;
  X_PC.translation() = p_P;
  return X_PC;
}

std::vector<CupCylinder> SuctionSolids(const SuctionCup& cup) {
  // Each solid runs along −z (away from the part) from `begin` to `begin + length`.
  const auto along = [](double begin, double radius, double length) {
    CupCylinder c;
    c.radius = radius;
    c.length = length;
    c.X_CS.translation() = Eigen::Vector3d(0, 0, -(begin + length / 2));
    return c;
  };
  const double body = cup.compliance + cup.standoff;
  const double stem = body + cup.cup_height;
  const double flange = stem + cup.stem_length;
  return {along(body, cup.cup_radius, cup.cup_height),
          along(stem, cup.stem_radius, cup.stem_length),
          along(flange, cup.flange_radius, cup.flange_thickness)};
}

geometry::TriangleMesh SuctionMesh(const Eigen::Isometry3d& X_PC, const SuctionCup& cup,
                                   int segments) {
  geometry::TriangleMesh mesh;
  for (const CupCylinder& solid : SuctionSolids(cup)) {
    const geometry::TriangleMesh piece =
        geometry::MakeCylinder(solid.radius, solid.length, segments).Transformed(X_PC * solid.X_CS);
    mesh.Append(piece);
  }
  return mesh;
}

std::vector<Eigen::Vector2d> SealTestPoints(const SuctionCup& cup) {
  const double r = cup.cup_radius;
  const double spacing = std::max(2 * cup.compliance, r / 12);
  std::vector<Eigen::Vector2d> points;
  const int lip = std::max(12, static_cast<int>(std::ceil(2 * std::numbers::pi * r / spacing)));
  for (int i = 0; i < lip; ++i) {
    const double a = 2 * std::numbers::pi * i / lip;
    points.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  const int half = static_cast<int>(std::floor(r / spacing));
  for (int i = -half; i <= half; ++i) {
    for (int j = -half; j <= half; ++j) {
      const Eigen::Vector2d q(i * spacing, j * spacing);
      if (q.norm() < r) points.push_back(q);
    }
  }
  return points;
}

bool Seals(const geometry::SignedDistanceField::Query& sdf, const Eigen::Isometry3d& X_PC,
           const std::vector<Eigen::Vector2d>& test_points, double compliance, double* worst) {
  double largest = 0;
  for (const Eigen::Vector2d& q : test_points) {
    const geometry::SdfSample s = sdf.Evaluate(X_PC * Eigen::Vector3d(q.x(), q.y(), 0));
    const double deviation =
        s.in_band ? std::abs(s.distance) : std::numeric_limits<double>::infinity();
    largest = std::max(largest, deviation);
    if (deviation > compliance && worst == nullptr) return false;
  }
  if (worst != nullptr) *worst = largest;
  return largest <= compliance;
}

bool SealsOnMesh(const geometry::CollisionMesh& mesh, const Eigen::Isometry3d& X_PC,
                 const std::vector<Eigen::Vector2d>& test_points, double compliance,
                 double* worst) {
  if (worst == nullptr) {
    return std::all_of(test_points.begin(), test_points.end(), [&](const Eigen::Vector2d& q) {
      return geometry::SurfaceWithin(mesh, X_PC * Eigen::Vector3d(q.x(), q.y(), 0), compliance);
    });
  }
  double largest = 0;
  for (const Eigen::Vector2d& q : test_points) {
    const double deviation =
        geometry::PointToSurfaceDistance(mesh, X_PC * Eigen::Vector3d(q.x(), q.y(), 0));
    largest = std::max(largest, deviation);
    if (deviation > compliance && worst == nullptr) return false;
  }
  if (worst != nullptr) *worst = largest;
  return largest <= compliance;
}

double SuctionUtilisation(const SuctionCup& cup, const Eigen::Isometry3d& X_PC,
                          const HeldLoad& load, const Eigen::Vector3d& gravity_P) {
  // The cup's force and moment on the part (about the contact), balancing the weight, in
  // newtons and newton-metres; n is the outward normal (the cup pulls along it).
  const Eigen::Vector3d n = -X_PC.linear().col(2);
  const Eigen::Vector3d arm_m = (load.center_of_mass_P - X_PC.translation()) * load.metres_per_unit;
  const Eigen::Vector3d weight = load.mass_kg * kGravity * load.load_factor * gravity_P;
  const Eigen::Vector3d force = -weight;
  const Eigen::Vector3d moment = -arm_m.cross(weight);
  const double s = cup.safety_factor;
  const double pull = force.dot(n);  // > 0: the cup must pull the part off the surface
  const double pull_load = pull > 0 ? s * pull : pull;  // compression helps, unscaled
  const double shear = s * (force - pull * n).norm();
  const double twist = s * std::abs(moment.dot(n));
  const double tilt = s * (moment - moment.dot(n) * n).norm();
  const double r = cup.cup_radius * load.metres_per_unit;
  const double seal = pull_load + 2 * tilt / r;
  const double friction =
      cup.mu > 0 ? pull_load + (shear + twist / r) / cup.mu
                 : (shear + twist > 0 ? std::numeric_limits<double>::infinity() : pull_load);
  return std::max(seal, friction) / cup.vacuum_force;
}

}  // namespace assemble::contact
