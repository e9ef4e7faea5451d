#pragma once

#include <cmath>
#include <memory>

#include "assemble/contact/gripper.h"
#include "assemble/geometry/primitives.h"
#include "assemble/plan/plan.h"

namespace assemble::plan::testing {

inline Eigen::Isometry3d At(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

// A 40 mm base plate and a block that sits on it; the block rests beside the plate first.
struct Fixture {
  explicit Fixture(geometry::Assembly a) : assembly(std::move(a)) { plan.assembly = &assembly; }
  geometry::Assembly assembly;
  Plan plan;
};

inline std::unique_ptr<Fixture> MakeFixture() {
  std::vector<geometry::Part> parts(2);
  parts[0].id = "plate";
  parts[0].mesh = geometry::MakeBox({40, 40, 4});
  parts[0].X_WP = At(0, 0, 2);
  parts[1].id = "block \"A\"";  // an id that needs escaping and a safe file name
  parts[1].mesh = geometry::MakeBox({10, 10, 10});
  parts[1].X_WP = At(0, 0, 9);
  auto f = std::make_unique<Fixture>(
      geometry::Assembly("demo", std::move(parts), geometry::Units::kMillimeter, {0, 0, 1}));
  Plan& plan = f->plan;
  plan.X_WP_rest = {At(0, 0, 2), At(40, 0, 5)};
  // The block as if it could not stand alone: the viewer draws its holder.
  plan.resting_status = {"computed", "in a holder"};
  plan.resting_note = {"", "waits in a holder"};
  plan.sequence = {0, 1};
  PlanStep base;
  base.part = 0;
  base.path = {At(0, 0, 2), At(0, 0, 2)};
  PlanStep block;
  block.part = 1;
  block.statics = {0};
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 10.0;
    block.path.push_back(At(40 * (1 - t), 0, 5 + 20 * std::sin(M_PI * t) + 4 * t));
  }
  block.insertion_start = 8;
  block.contact.kind = PlanContact::Kind::kGrasp;
  block.contact.points_P = {{0, -5, 0}, {0, 5, 0}};
  block.contact.normals_P = {{0, -1, 0}, {0, 1, 0}};
  block.contact.quality = 0.12;
  block.path_length = PathLength(f->assembly.part(1), block.path);
  plan.steps = {base, block};
  // Fingers pointing down (approach −z), closing along y, centred on the block.
  plan.gripper = contact::ResolveGripper({}, f->assembly.Diagonal());
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  plan.steps[1].contact.X_PG.linear() = R;
  return f;
}

}  // namespace assemble::plan::testing
