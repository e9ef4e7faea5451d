#include "assemble/contact/push.h"

#include <cmath>
#include <nlopt.hpp>
#include <vector>

#include "assemble/common/error.h"

namespace assemble::contact {

namespace {

// The 6 × 3 grasp map of one contact: G F = [F; offset × F / L].
Eigen::Matrix<double, 6, 3> GraspMap(const Eigen::Vector3d& offset, double characteristic_length) {
  Eigen::Matrix3d cross;
  cross << 0, -offset.z(), offset.y(), offset.z(), 0, -offset.x(), -offset.y(), offset.x(), 0;
  Eigen::Matrix<double, 6, 3> G;
  G.topRows<3>().setIdentity();
  G.bottomRows<3>() = cross / characteristic_length;
  return G;
}

struct ProblemData {
  Eigen::Matrix3d H;       // GᵀG + λ I
  Eigen::Vector3d g;       // Gᵀ W
  Eigen::Vector3d normal;  // inward, unit
  double mu;
};

// ‖G F − W‖² + λ‖F‖² up to the constant ‖W‖²: Fᵀ H F − 2 gᵀ F.
double Objective(unsigned, const double* x, double* grad, void* data) {
  const auto& d = *static_cast<const ProblemData*>(data);
  const Eigen::Map<const Eigen::Vector3d> f(x);
  const Eigen::Vector3d hf = d.H * f;
  if (grad) Eigen::Vector3d::Map(grad) = 2 * (hf - d.g);
  return f.dot(hf) - 2 * d.g.dot(f);
}

// F_t² − μ² F_n² ≤ 0.
double ConeConstraint(unsigned, const double* x, double* grad, void* data) {
  const auto& d = *static_cast<const ProblemData*>(data);
  const Eigen::Map<const Eigen::Vector3d> f(x);
  const double fn = f.dot(d.normal);
  const Eigen::Vector3d ft = f - fn * d.normal;
  if (grad) Eigen::Vector3d::Map(grad) = 2 * ft - 2 * d.mu * d.mu * fn * d.normal;
  return ft.squaredNorm() - d.mu * d.mu * fn * fn;
}

// −F_n ≤ 0 (push, never pull; also keeps SLSQP off the cone's lower nappe).
double PushConstraint(unsigned, const double* x, double* grad, void* data) {
  const auto& d = *static_cast<const ProblemData*>(data);
  const Eigen::Map<const Eigen::Vector3d> f(x);
  if (grad) Eigen::Vector3d::Map(grad) = -d.normal;
  return -f.dot(d.normal);
}

bool InCone(const Eigen::Vector3d& f, const Eigen::Vector3d& normal, double mu) {
  const double fn = f.dot(normal);
  return fn >= 0 && (f - fn * normal).norm() <= mu * fn;
}

}  // namespace

Eigen::Vector3d ProjectOntoFrictionCone(const Eigen::Vector3d& force,
                                        const Eigen::Vector3d& inward_normal, double mu) {
  const double fn = force.dot(inward_normal);
  const Eigen::Vector3d ft = force - fn * inward_normal;
  const double t = ft.norm();
  if (fn >= 0 && t <= mu * fn) return force;          // inside
  if (mu * t <= -fn) return Eigen::Vector3d::Zero();  // inside the polar cone: the apex
  // Onto the boundary ray (1, μ) in the (F_n, |F_t|) half-plane.
  const double projected_fn = (fn + mu * t) / (1 + mu * mu);
  Eigen::Vector3d result = projected_fn * inward_normal;
  if (t > 0) result += mu * projected_fn * ft / t;
  return result;
}

std::optional<Wrench> RequiredWrench(const std::vector<Eigen::Isometry3d>& motion_W, double mass,
                                     const Eigen::Vector3d& center_of_mass_P,
                                     const Eigen::Matrix3d& inertia_P,
                                     double characteristic_length) {
  ASSEMBLE_THROW_UNLESS(mass > 0 && characteristic_length > 0,
                        "required wrench: mass {} and characteristic length {} must be positive",
                        mass, characteristic_length);
  if (motion_W.size() < 2) return std::nullopt;
  const Eigen::Isometry3d& X0 = motion_W.front();
  const Eigen::Matrix3d R0t = X0.linear().transpose();
  for (std::size_t k = 1; k < motion_W.size(); ++k) {
    const Eigen::Isometry3d& X1 = motion_W[k];
    const Eigen::Vector3d v = R0t * (X1 * center_of_mass_P - X0 * center_of_mass_P);
    const Eigen::AngleAxisd rotation(Eigen::Matrix3d(X1.linear() * R0t));
    const Eigen::Vector3d omega = R0t * (rotation.angle() * rotation.axis());
    // Segments shorter than 1e-12 of the part's size are no motion.
    if (v.norm() + omega.norm() * characteristic_length <= 1e-12 * characteristic_length) continue;
    Wrench w;
    w << mass * v, inertia_P * omega / characteristic_length;
    return Wrench(w * (mass / w.norm()));
  }
  return std::nullopt;
}

PushSolution SolvePushForce(const Eigen::Vector3d& offset, const Eigen::Vector3d& inward_normal,
                            const Wrench& target, double mu, double characteristic_length,
                            double regularization) {
  const double scale = target.norm();
  ASSEMBLE_THROW_UNLESS(scale > 0 && std::isfinite(scale), "push target wrench must be non-zero");
  const Eigen::Vector3d u = inward_normal.normalized();
  const Eigen::Matrix<double, 6, 3> G = GraspMap(offset, characteristic_length);
  // Work with W / ‖W‖ so that the tolerances below are relative.
  const Wrench b = target / scale;
  ProblemData data;
  data.H = G.transpose() * G + regularization * Eigen::Matrix3d::Identity();
  data.g = G.transpose() * b;
  data.normal = u;
  data.mu = mu;

  PushSolution solution;
  Eigen::Vector3d f = data.H.ldlt().solve(data.g);
  if (InCone(f, u, mu)) {
    solution.closed_form = true;
  } else {
    // The unconstrained optimum lies outside the cone, so the constrained one is on its boundary
    // or at the apex; start SLSQP from the projection (or from a small inward push at the apex,
    // where the cone constraint's gradient vanishes).
    Eigen::Vector3d start = ProjectOntoFrictionCone(f, u, mu);
    if (start.norm() < 1e-6) start = 1e-3 * u;
    nlopt::opt optimizer(nlopt::LD_SLSQP, 3);
    optimizer.set_min_objective(Objective, &data);
    optimizer.add_inequality_constraint(ConeConstraint, &data, 1e-12);
    optimizer.add_inequality_constraint(PushConstraint, &data, 1e-12);
    optimizer.set_xtol_rel(1e-9);
    optimizer.set_ftol_abs(1e-14);
    optimizer.set_maxeval(200);
    std::vector<double> x(start.data(), start.data() + 3);
    double value = 0;
    try {
      optimizer.optimize(x, value);
      f = Eigen::Vector3d(x[0], x[1], x[2]);
    } catch (const nlopt::roundoff_limited&) {
      f = Eigen::Vector3d(x[0], x[1], x[2]);  // the best point found is still usable
    } catch (const std::exception&) {
      f = start;  // solver failure: fall back to the feasible starting point
    }
    if (!f.allFinite()) f = start;
    f = ProjectOntoFrictionCone(f, u, mu);
    if (Objective(3, start.data(), nullptr, &data) < Objective(3, f.data(), nullptr, &data))
      f = start;
  }
  solution.residual = (G * f - b).norm();
  solution.force = f * scale;
  return solution;
}

}  // namespace assemble::contact
