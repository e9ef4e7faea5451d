#include "assemble/disassembly/removal.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/common/timer.h"
#include "assemble/disassembly/cage.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/mesh_penetration.h"
#include "assemble/geometry/penetration.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/sdf.h"
#include "assemble/physics/push_simulator.h"

namespace assemble::disassembly {
using geometry::Assembly;
using geometry::PartGeometry;
using geometry::SignedDistanceField;

const char* ToString(RemovalMethod method) {
  switch (method) {
    case RemovalMethod::kTranslation:
      return "translation";
    case RemovalMethod::kPhysics:
      return "physics";
  }
  return "unknown";
}

namespace {

// True when the boxes are at least `gap` apart along some axis.
bool Separated(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b, double gap) {
  for (int k = 0; k < 3; ++k) {
    if (a.min()[k] >= b.max()[k] + gap || b.min()[k] >= a.max()[k] + gap) return true;
  }
  return false;
}

void AddDirection(std::vector<Eigen::Vector3d>* directions, const Eigen::Vector3d& d) {
  if (!(d.norm() > 1e-9) || !d.allFinite()) return;
  const Eigen::Vector3d u = d.normalized();
  for (const Eigen::Vector3d& e : *directions) {
    if (e.dot(u) > std::cos(1.0 * M_PI / 180.0)) return;  // within 1°: a duplicate
  }
  directions->push_back(u);
}

// How far the part's surface moves off itself when the part is turned about the axis `e_P`
// through `centre_P` (both in the part frame): the largest |signed distance| of the turned
// samples (at most 256 of them, evenly by index), over three turns chosen to be no multiple of
// any small-order symmetry (37°, 71°, 143°). About zero for a solid of revolution about that
// axis (its faceting aside), about a thread's depth for a threaded one, whose surface only a
// screw motion carries onto itself.
double TurnDeviation(const geometry::SignedDistanceField& sdf,
                     const std::vector<Eigen::Vector3d>& samples_P,
                     const Eigen::Vector3d& centre_P, const Eigen::Vector3d& e_P) {
  const geometry::SignedDistanceField::Query query(sdf);
  double deviation = 0;
  const std::size_t n = samples_P.size(), count = std::min<std::size_t>(n, 256);
  for (const double degrees : {37.0, 71.0, 143.0}) {
    const Eigen::AngleAxisd turn(degrees * M_PI / 180.0, e_P.normalized());
    for (std::size_t j = 0; j < count; ++j) {
      const Eigen::Vector3d& p = samples_P[j * n / count];
      deviation = std::max(deviation, std::abs(query.Distance(centre_P + turn * (p - centre_P))));
    }
  }
  return deviation;
}

}  // namespace

struct PhysicsRemovalOracle::Model {
  const Assembly* assembly = nullptr;
  RemovalOptions options;
  double diagonal = 0;
  double tolerance = 0;  // global penetration tolerance (length)
  double clearance = 0;
  struct PartData {
    std::vector<Eigen::Vector3d> samples;  // part frame
    Eigen::AlignedBox3d bounds_P;
    Eigen::AlignedBox3d bounds_W;  // at the assembled pose
    double tolerance = 0;          // global tolerance, at least half this part's SDF voxel
    std::vector<Eigen::Vector3d> sweep_directions;
    std::vector<Eigen::Vector3d> push_axes;  // unit axes for forces and screw torques
    std::vector<Eigen::Vector3d> hull;       // convex hull vertices (part frame), for the table
  };
  bool has_table = false;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double table_height = 0;

  // True when the part at X_WM reaches below the table by more than the tolerance.
  bool BelowTable(std::size_t moving, const Eigen::Isometry3d& X_WM) const {
    if (!has_table) return false;
    const double floor = table_height - parts[moving].tolerance;
    for (const Eigen::Vector3d& v : parts[moving].hull) {
      if (up.dot(X_WM * v) < floor) return true;
    }
    return false;
  }
  std::vector<PartData> parts;
  // Per part and push axis line (index part * kAxisLines + push axis / 2: the push axes are
  // ± pairs, e then -e): whether the part is a solid of revolution about that line through its
  // centre of mass (1), not (0), or not known yet (-1). Filled on first use by any thread (each
  // entry is a pure function of the part).
  static constexpr std::size_t kAxisLines = 3;
  std::unique_ptr<std::atomic<std::int8_t>[]> revolves;
  std::vector<std::vector<double>> initial_overlap;  // [a][b], symmetric
  mutable physics::ContactSampleCache sample_cache;  // the pushes' contact samples, per part
  std::unique_ptr<CageGrid> cage;                   // RemovalOptions::cage_proofs

  // Penetration of `moving` into `fixed` (and back) tolerated during a motion, on top of what
  // each sample already had at the start (see SampleMarch).
  double Allowed(std::size_t moving, std::size_t fixed) const {
    return std::max(parts[moving].tolerance, parts[fixed].tolerance);
  }

  // The first travel t >= 0 along d at which the moving part's box is `clearance` clear of every
  // static box (a translated box is the box translated): the earliest among t = 0 and the travels
  // at which the box leaves a static box's slab along one axis, checked in order.
  double TravelToClear(std::size_t moving, const std::vector<std::size_t>& statics,
                       const Eigen::Vector3d& d) const {
    const Eigen::AlignedBox3d& a = parts[moving].bounds_W;
    std::vector<double> candidates = {0.0};
    for (const std::size_t s : statics) {
      const Eigen::AlignedBox3d& b = parts[s].bounds_W;
      for (int k = 0; k < 3; ++k) {
        if (d[k] > 1e-12) candidates.push_back((b.max()[k] + clearance - a.min()[k]) / d[k]);
        if (d[k] < -1e-12) candidates.push_back((b.min()[k] - clearance - a.max()[k]) / d[k]);
      }
    }
    std::sort(candidates.begin(), candidates.end());
    const double nudge = 1e-9 * diagonal;  // past the slab's face, against rounding
    for (const double t : candidates) {
      if (t < 0) continue;
      const double at = t == 0 ? 0.0 : t + nudge;
      Eigen::AlignedBox3d box = a;
      box.translate(at * d);
      if (std::all_of(statics.begin(), statics.end(), [&](std::size_t s) {
            return Separated(box, parts[s].bounds_W, clearance);
          })) {
        return at;
      }
    }
    return std::numeric_limits<double>::infinity();
  }

  // One sample on a straight line through one field: q(t) = q0 + t·dq in the field's frame, for
  // t in [0, end]. Returns the first t at which it is deeper than its allowance plus `allowed`
  // (infinity if never). The allowance is the overlap present at the start, forgiven per sample;
  // it only shrinks as the sample moves out (it never grows back). A sample that starts beyond
  // the field's interior band cannot be measured and is not tracked until it reads inside the
  // band. This is what lets the Factory nut, whose thread crests sit 0.74 mm inside the bolt as
  // modelled, be tested at all without letting it slide through the threads: every other
  // sample, and every crest once it moves, is held to the tolerance.
  //
  // Conservative advancement along the sample's own line: a sample at distance φ can move
  // φ + allowance + allowed before it could be deeper than it may be (the field is 1-Lipschitz),
  // one beyond the field's band can move its distance to the field's box, and one at its limit
  // moves by `min_step` and is checked again, so sliding along a face is allowed within the
  // tolerance. (Stepping only φ, as before, took twice the lookups: 8.8 M → 4.2 M on Fabrica's
  // plumber's block, where samples slide along bores.) Each sample marches alone, so the
  // few in contact take the small steps and the rest a handful of long ones (a sweep used to
  // step every sample by the smallest distance of all).
  //
  // `end_blocks`: another sample is already known to be blocked at `end`, so only a block
  // before it counts, and a sample whose march reaches `end` itself stops there without the
  // lookup (it could at best tie). In the sweeps that fail, 17 % of the lookups were that one.
  static double SampleMarch(const SignedDistanceField::Query& query,
                            const SignedDistanceField& field, const Eigen::AlignedBox3d& box,
                            double band, const Eigen::Vector3d& q0, const Eigen::Vector3d& dq,
                            double end, bool end_blocks, double min_step, double allowed) {
    // The stretch of the line within the band around the field's box (a slab test): beyond it the
    // sample is farther than the band from the part and cannot block, so it starts there and stops
    // where it leaves (a line leaves a box once).
    double t_in = 0, t_out = end;
    for (int k = 0; k < 3; ++k) {
      const double lo = box.min()[k] - band, hi = box.max()[k] + band;
      if (dq[k] == 0) {
        if (q0[k] < lo || q0[k] > hi) return std::numeric_limits<double>::infinity();
        continue;
      }
      double t1 = (lo - q0[k]) / dq[k], t2 = (hi - q0[k]) / dq[k];
      if (t1 > t2) std::swap(t1, t2);
      t_in = std::max(t_in, t1);
      t_out = std::min(t_out, t2);
    }
    if (!(t_in <= t_out) || (end_blocks && t_in >= end)) {
      return std::numeric_limits<double>::infinity();
    }
    double allowance = 0;
    bool tracked = true;
    bool first = t_in == 0;  // starting inside the band: its allowance is measured there
    for (double t = t_in;;) {
      const Eigen::Vector3d q = q0 + t * dq;
      const double outside = box.exteriorDistance(q);
      double step;
      if (outside > band) {
        allowance = 0;
        tracked = true;
        step = outside;
      } else {
        const double phi = query.Distance(q);
        const bool saturated = phi <= -0.98 * field.interior_band();
        if (first) {
          tracked = !saturated;
          allowance = saturated ? 0.0 : std::max(0.0, -phi);
        } else if (saturated) {
          // Deeper than the field measures: blocked unless it started (and stayed) that deep.
          if (tracked) return t;
        } else {
          if (!tracked) allowance = std::max(0.0, -phi);  // back inside the band: from here on
          tracked = true;
          allowance = std::min(allowance, std::max(0.0, -phi));
          if (-phi - allowance - allowed > 0) return t;
        }
        step = phi + allowance + allowed;
      }
      first = false;
      if (t >= t_out) return std::numeric_limits<double>::infinity();
      t = std::min(t_out, t + std::max(step, min_step));
      if (end_blocks && t >= end) return std::numeric_limits<double>::infinity();
    }
  }

  // Straight-line sweep along `d` until the part's box is clear of every other.
  Removal Sweep(std::size_t moving, PartSet others, const Eigen::Vector3d& d) const {
    Removal removal;
    removal.method = RemovalMethod::kTranslation;
    removal.direction_W = d;
    removal.translation_sweeps = 1;
    const Eigen::Isometry3d X_start = assembly->part(moving).X_WP;
    const std::vector<std::size_t> statics = Members(others);
    const double to_clear = TravelToClear(moving, statics, d);
    double end = std::min(to_clear, 3 * diagonal);
    // The table: the hull's lowest point moves linearly with the travel.
    double table_at = std::numeric_limits<double>::infinity();
    if (has_table) {
      double lowest = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3d& v : parts[moving].hull) {
        lowest = std::min(lowest, up.dot(X_start * v));
      }
      const double floor = table_height - parts[moving].tolerance;
      if (lowest < floor) {
        table_at = 0;
      } else if (up.dot(d) < 0) {
        table_at = (lowest - floor) / -up.dot(d);
      }
    }
    if (table_at <= end) end = table_at;
    // Between two checks no sample moves more than half the allowed penetration.
    const double min_step = 0.5 * parts[moving].tolerance;
    const PartData& m = parts[moving];
    const PartGeometry& mg = assembly->geometry(moving);
    const SignedDistanceField& moving_sdf = mg.sdf();
    std::optional<SignedDistanceField::Query> moving_query;
    double blocked_at = std::numeric_limits<double>::infinity();
    std::size_t blocker = 0;
    for (const std::size_t s : statics) {
      const PartData& sd = parts[s];
      const SignedDistanceField& static_sdf = assembly->geometry(s).sdf();
      const double band = std::max(static_sdf.exterior_band(), moving_sdf.exterior_band());
      const double allowed = Allowed(moving, s);
      const double horizon = std::min(end, blocked_at);
      // Boxes apart by more than the band over the whole travel: nothing to check.
      Eigen::AlignedBox3d swept = m.bounds_W;
      swept.extend(Eigen::AlignedBox3d(m.bounds_W).translate(horizon * d));
      if (Separated(swept, sd.bounds_W, band)) continue;
      const Eigen::Isometry3d& X_WS = assembly->part(s).X_WP;
      const Eigen::Isometry3d X_SM = X_WS.inverse() * X_start;
      // The moving part's samples in the static field, moving along d ...
      const SignedDistanceField::Query static_query(static_sdf);
      const Eigen::Vector3d d_S = X_WS.linear().transpose() * d;
      for (const Eigen::Vector3d& p : m.samples) {
        const double t = SampleMarch(static_query, static_sdf, sd.bounds_P, band, X_SM * p, d_S,
                                     std::min(end, blocked_at), blocked_at <= end, min_step,
                                     allowed);
        if (t < blocked_at) {
          blocked_at = t;
          blocker = s;
        }
      }
      // ... and the static part's samples in the moving field, moving along -d.
      if (!moving_query) moving_query.emplace(moving_sdf);
      const Eigen::Isometry3d X_MS = X_SM.inverse();
      const Eigen::Vector3d d_M = -(X_start.linear().transpose() * d);
      for (const Eigen::Vector3d& p : sd.samples) {
        const double t = SampleMarch(*moving_query, moving_sdf, m.bounds_P, band, X_MS * p, d_M,
                                     std::min(end, blocked_at), blocked_at <= end, min_step,
                                     allowed);
        if (t < blocked_at) {
          blocked_at = t;
          blocker = s;
        }
      }
    }
    if (table_at <= blocked_at && table_at <= std::min(to_clear, 3 * diagonal)) {
      return removal;  // blocked by the table in every state (no blocker part)
    }
    if (std::isfinite(blocked_at)) {
      removal.blockers |= Bit(blocker);
      return removal;
    }
    if (!(to_clear <= 3 * diagonal)) {
      removal.blockers = others;  // never clear within the travel: blamed on everything present
      return removal;
    }
    removal.feasible = true;
    Eigen::Isometry3d X_end = X_start;
    X_end.translation() += to_clear * d;
    removal.path_W = {X_start, X_end};
    return removal;
  }
};

std::optional<PartSet> AttemptMemory::KnownFailure(std::size_t part, std::size_t attempt,
                                                   PartSet others) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto& per_part = failures_.at(part);
  if (attempt >= per_part.size()) return std::nullopt;
  for (const PartSet b : per_part[attempt]) {
    if (IsSubset(b, others)) return b;
  }
  return std::nullopt;
}

void AttemptMemory::RecordFailure(std::size_t part, std::size_t attempt, PartSet near) {
  const std::lock_guard<std::mutex> lock(mutex_);
  auto& per_part = failures_.at(part);
  if (attempt >= per_part.size()) per_part.resize(attempt + 1);
  std::vector<PartSet>& sets = per_part[attempt];
  if (std::any_of(sets.begin(), sets.end(), [&](PartSet b) { return IsSubset(b, near); })) return;
  std::erase_if(sets, [&](PartSet b) { return IsSubset(near, b); });
  sets.push_back(near);
}

PhysicsRemovalOracle::PhysicsRemovalOracle(const Assembly& assembly, const RemovalOptions& options)
    : model_(std::make_unique<Model>()) {
  Model& m = *model_;
  const std::size_t n = assembly.num_parts();
  ASSEMBLE_THROW_UNLESS(n <= kMaxParts, "disassembly supports at most {} parts, got {}", kMaxParts,
                        n);
  m.assembly = &assembly;
  m.options = options;
  m.diagonal = assembly.Diagonal();
  m.tolerance = options.penetration_tolerance_relative * m.diagonal;
  m.clearance = options.clearance_relative * m.diagonal;
  m.parts.resize(n);
  m.revolves = std::make_unique<std::atomic<std::int8_t>[]>(n * Model::kAxisLines);
  for (std::size_t j = 0; j < n * Model::kAxisLines; ++j) m.revolves[j] = -1;
  // Each part's set-up is dominated by its signed distance field, whose build time grows with the
  // surface area in voxels and the triangle count (measured: ~0.8 µs per band voxel, ~18 µs per
  // triangle; the count before SdfOptions' simplification, so dense meshes are overestimated,
  // which only moves them earlier). The parts are taken longest first from a shared counter
  // (longest-processing-time scheduling), so the last part to start is a short one and no core
  // idles waiting on a long one.
  // A part that may be a moved copy of another (PartGeometry::copy_of) usually shares that part's
  // field and costs its samples only, so such parts go last, when their sources are being built.
  std::vector<std::size_t> order(n);
  std::vector<double> cost(n);
  for (std::size_t i = 0; i < n; ++i) {
    const geometry::TriangleMesh& mesh = assembly.part(i).mesh;
    const double voxel = mesh.Diagonal() / geometry::SdfOptions{}.resolution;
    cost[i] = assembly.geometry(i).copy_of() != nullptr
                  ? 0.0
                  : 3.2 * mesh.SurfaceArea() / (voxel * voxel) + 18.0 * mesh.faces.size();
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  std::atomic<std::size_t> next{0};
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t) {
    const std::size_t i = order[next.fetch_add(1)];
    Model::PartData& pd = m.parts[i];
    const PartGeometry& g = assembly.geometry(i);
    const geometry::Part& part = assembly.part(i);
    pd.samples = geometry::SampleSurfaceUniform(part.mesh,
                                                static_cast<std::size_t>(options.samples_per_part),
                                                /*seed=*/i + 1)
                     .points;
    for (const Eigen::Vector3d& p : g.samples().points) pd.samples.push_back(p);
    // And the mesh's vertices (at most 2048, evenly by index): corners are where a sweep that
    // slides along a face first cuts into a neighbour, and the area samples missed one on
    // the IKEA box (a panel corner 0.0028 deep in the next panel, beyond what verify allows).
    for (const Eigen::Vector3d& v : geometry::PenetrationProbes(part.mesh, 0)) {
      pd.samples.push_back(v);
    }
    pd.bounds_P = part.mesh.Bounds();
    pd.bounds_W = geometry::TransformedBox(pd.bounds_P, part.X_WP);
    pd.tolerance = std::max(m.tolerance, 0.5 * g.sdf().voxel_size());
    pd.hull = g.hull_vertices();
    g.collision_mesh();
  });
  if (options.table) {
    m.has_table = true;
    m.up = assembly.up().normalized();
    m.table_height = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      for (const Eigen::Vector3d& v : m.parts[i].hull) {
        m.table_height = std::min(m.table_height, m.up.dot(assembly.part(i).X_WP * v));
      }
    }
  }
  if (options.cage_proofs && options.use_physics) {
    m.cage = std::make_unique<CageGrid>(assembly, m.has_table, m.up, m.table_height);
  }
  // Overlaps already present at the assembled pose are allowed (measured, per pair).
  m.initial_overlap.assign(n, std::vector<double>(n, 0.0));
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      if (!Separated(m.parts[a].bounds_W, m.parts[b].bounds_W, 0)) pairs.emplace_back(a, b);
    }
  }
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t k) {
    const auto [a, b] = pairs[k];
    const double depth = geometry::PenetrationDepth(assembly.geometry(a), assembly.part(a).X_WP,
                                                    assembly.geometry(b), assembly.part(b).X_WP);
    m.initial_overlap[a][b] = m.initial_overlap[b][a] = depth;
  });
  // Candidate directions.
  for (std::size_t i = 0; i < n; ++i) {
    Model::PartData& pd = m.parts[i];
    const geometry::Part& part = assembly.part(i);
    const Eigen::Matrix3d axes_W =
        part.X_WP.linear() * assembly.geometry(i).mass_properties().principal_axes;
    std::vector<Eigen::Vector3d>& dirs = pd.sweep_directions;
    if (options.directions == DirectionSet::kWorldAxes) {
      for (int k = 0; k < 3; ++k) {
        for (double s : {1.0, -1.0}) {
          AddDirection(&dirs, s * Eigen::Vector3d::Unit(k));
          pd.push_axes.push_back(s * Eigen::Vector3d::Unit(k));
        }
      }
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      for (double s : {1.0, -1.0}) {
        AddDirection(&dirs, s * axes_W.col(k));
        pd.push_axes.push_back(s * axes_W.col(k));
      }
    }
    for (int k = 0; k < 3; ++k) {
      for (double s : {1.0, -1.0}) AddDirection(&dirs, s * Eigen::Vector3d::Unit(k));
    }
    // Contact normals at the assembled pose: the static parts' SDF gradients at the moving
    // part's samples that touch them point away from each contact; their sum moves away from all.
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    for (std::size_t s = 0; s < n; ++s) {
      if (s == i || Separated(pd.bounds_W, m.parts[s].bounds_W, m.clearance)) continue;
      const Eigen::Isometry3d X_SM = assembly.part(s).X_WP.inverse() * part.X_WP;
      const SignedDistanceField::Query query(assembly.geometry(s).sdf());
      const double touch = 2 * assembly.geometry(s).sdf().voxel_size();
      Eigen::Vector3d sum_s = Eigen::Vector3d::Zero();
      for (std::size_t k = 0; k < pd.samples.size(); k += 4) {
        const geometry::SdfSample sample = query.Evaluate(X_SM * pd.samples[k]);
        if (sample.distance < touch && sample.gradient.norm() > 0.5) {
          sum_s += assembly.part(s).X_WP.linear() * sample.gradient.normalized();
        }
      }
      if (sum_s.norm() > 0) {
        AddDirection(&dirs, sum_s);
        normal_sum += sum_s.normalized();
      }
    }
    AddDirection(&dirs, normal_sum);
    // Diagonals of the principal axes: an L-shaped slot needs two axes at once.
    for (int a = 0; a < 3; ++a) {
      for (int b = a + 1; b < 3; ++b) {
        for (double sa : {1.0, -1.0}) {
          for (double sb : {1.0, -1.0})
            AddDirection(&dirs, sa * axes_W.col(a) + sb * axes_W.col(b));
        }
      }
    }
  }
}

PhysicsRemovalOracle::~PhysicsRemovalOracle() = default;

double PhysicsRemovalOracle::penetration_tolerance() const { return model_->tolerance; }
double PhysicsRemovalOracle::initial_overlap(std::size_t a, std::size_t b) const {
  return model_->initial_overlap.at(a).at(b);
}
const std::vector<Eigen::Vector3d>& PhysicsRemovalOracle::sweep_directions(std::size_t part) const {
  return model_->parts.at(part).sweep_directions;
}

Removal PhysicsRemovalOracle::TryRemove(const RemovalRequest& request) const {
  const Model& m = *model_;
  const std::size_t part = request.part;
  ASSEMBLE_THROW_UNLESS(part < m.parts.size(), "TryRemove: part {} of {}", part, m.parts.size());
  const PartSet others = request.others & ~Bit(part) & FullSet(m.parts.size());
  Removal failure;
  AttemptMemory* const memory = request.memory;
  const std::size_t num_sweeps = m.parts[part].sweep_directions.size();
  // 1. Straight translations, in order; the first that clears wins. A sweep stops at the first
  //    part it would enter, so it fails again wherever that part is present.
  if (request.effort != RemovalEffort::kPhysics) {
    for (std::size_t k = 0; k < num_sweeps; ++k) {
      if (const auto known = memory ? memory->KnownFailure(part, k, others) : std::nullopt) {
        ++failure.sweeps_skipped;
        failure.blockers |= *known;
        continue;
      }
      Removal sweep = m.Sweep(part, others, m.parts[part].sweep_directions[k]);
      failure.translation_sweeps += sweep.translation_sweeps;
      failure.blockers |= sweep.blockers;
      if (sweep.feasible) {
        sweep.translation_sweeps = failure.translation_sweeps;
        sweep.sweeps_skipped = failure.sweeps_skipped;
        return sweep;
      }
      if (memory) memory->RecordFailure(part, k, sweep.blockers & others);
    }
  }
  if (!m.options.use_physics || request.effort == RemovalEffort::kTranslation) return failure;

  // 2a. A caged part fails every push: say so without simulating any. The slack is the most any
  //     sample may penetrate (tolerance plus the overlap it started with) and one tolerance more.
  if (m.cage) {
    double slack = m.parts[part].tolerance;
    for (std::size_t s : Members(others)) {
      slack = std::max(slack, m.Allowed(part, s) + m.initial_overlap[part][s]);
    }
    slack += m.parts[part].tolerance;
    if (const std::optional<PartSet> cage = m.cage->Caged(part, others, slack)) {
      // The cage alone makes the question fail, wherever its parts are all present.
      failure.blockers = *cage;
      failure.caged = true;
      return failure;
    }
  }

  // 2. Pushes: force f = m e_j along each ± axis, alone and with a screw torque ± about e_j
  //    (torque scaled like the force: the moment about e_j times e_j per unit length), and for
  //    the inertia-axis set also along the diagonals of two axes.
  const geometry::MassProperties& mass = m.assembly->geometry(part).mass_properties();
  const Eigen::Isometry3d& X_WP = m.assembly->part(part).X_WP;
  struct Push {
    Eigen::Vector3d force, torque;
  };
  std::vector<Push> pushes;
  const std::vector<Eigen::Vector3d>& axes = m.parts[part].push_axes;
  for (const Eigen::Vector3d& e : axes)
    pushes.push_back({mass.volume * e, Eigen::Vector3d::Zero()});
  // Screw torques about each axis, scaled by the moment of inertia so that, in the overdamped
  // dynamics (twist = mobility × wrench), the commanded rotation is one turn per 1/16 of the part's
  // size of travel: the order of common thread pitches (an M16 nut: 2 mm on a 39 mm part). The
  // thread's flanks correct the rest.
  // A thread is a helix about an axis of (near) rotational symmetry of the part, so the screws
  // go about the most symmetric axes first: those whose inertia about the two directions
  // perpendicular to them is most nearly equal. This only reorders them (the first success in
  // the order wins, so it saves the failed screws tried before the right one: 8 of 14 pushes on
  // the M16 nut).
  const double pitch = m.assembly->part(part).mesh.Diagonal() / 16.0;
  std::vector<std::pair<double, std::size_t>> by_symmetry;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const Eigen::Vector3d e_P = X_WP.linear().transpose() * axes[k];
    Eigen::Matrix<double, 3, 2> plane;
    plane.col(0) = e_P.unitOrthogonal();
    plane.col(1) = e_P.cross(plane.col(0));
    const Eigen::Matrix2d transverse = plane.transpose() * mass.inertia * plane;
    const Eigen::Vector2d moments =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(transverse).eigenvalues();
    by_symmetry.emplace_back((moments[1] - moments[0]) / std::max(moments.sum(), 1e-300), k);
  }
  std::stable_sort(by_symmetry.begin(), by_symmetry.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  // A screw about an axis the part is a solid of revolution about only spins it in place: the
  // contacts are frictionless (PushOptions::friction 0), so the turn does not change what the
  // push along that axis (tried above) does, and on an axle it spins until the headway test
  // stops it (the generated bearings, caps and collars on their shafts: 9 of the 24 s of screws
  // on 14 generated blueprints). Such screws are skipped. A part counts as one when turning it
  // moves its surface off itself by less than a voxel of its own field, the resolution the
  // simulator sees it at (a thread moves it by its depth: the M16 nut's and bolt's by more than
  // the field's 2-voxel band).
  const auto revolves_about = [&](std::size_t k) {
    std::atomic<std::int8_t>& known = m.revolves[part * Model::kAxisLines + k / 2];
    if (known.load() < 0) {
      const geometry::SignedDistanceField& sdf = m.assembly->geometry(part).sdf();
      const double deviation =
          TurnDeviation(sdf, m.parts[part].samples, mass.center_of_mass,
                        X_WP.linear().transpose() * axes[k]);
      known.store(deviation < sdf.voxel_size() ? 1 : 0);
    }
    return known.load() == 1;
  };
  // A screw torque about an axis the part is not nearly round about (see
  // RemovalOptions::max_screw_anisotropy) mostly only jams it in its seat: of the 3,102 screw
  // pushes in the full enumeration of 40 corpus blueprints (38 % of their push time), none
  // removed a part; but on 2 of the 1,000 an L bracket is twisted out from under a cover. The
  // spread across the axis is the second moment of volume Σ = ½ tr(I) 1 - I in the plane
  // normal to it.
  const Eigen::Matrix3d spread =
      0.5 * mass.inertia.trace() * Eigen::Matrix3d::Identity() - mass.inertia;
  const auto round_about = [&](const Eigen::Vector3d& e_P) {
    // The world-axes baseline screws about every axis, as Assemble-Them-All turns every part.
    if (m.options.max_screw_anisotropy >= 1 || m.options.directions != DirectionSet::kInertiaAxes)
      return true;
    Eigen::Matrix<double, 3, 2> plane;
    plane.col(0) = e_P.unitOrthogonal();
    plane.col(1) = e_P.cross(plane.col(0));
    const Eigen::Vector2d s =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(plane.transpose() * spread * plane)
            .eigenvalues();
    const double anisotropy = (s[1] - s[0]) / std::max(s.sum(), 1e-300);
    return anisotropy <= m.options.max_screw_anisotropy;
  };
  for (const auto& [asymmetry, k] : by_symmetry) {
    const Eigen::Vector3d& e = axes[k];
    const Eigen::Vector3d e_P = X_WP.linear().transpose() * e;
    if (!round_about(e_P)) continue;
    if (k / 2 < Model::kAxisLines && revolves_about(k)) continue;
    const double moment = e_P.dot(mass.inertia * e_P);
    for (double s : {1.0, -1.0}) {
      pushes.push_back({mass.volume * e, s * moment * (2 * M_PI / pitch) * e});
    }
  }
  if (m.options.directions == DirectionSet::kInertiaAxes) {
    for (std::size_t a = 0; a < axes.size(); a += 2) {
      for (std::size_t b = a + 2; b < axes.size(); b += 2) {
        for (double sa : {1.0, -1.0}) {
          for (double sb : {1.0, -1.0}) {
            pushes.push_back({mass.volume * (sa * axes[a] + sb * axes[b]).normalized(),
                              Eigen::Vector3d::Zero()});
          }
        }
      }
    }
  }
  const std::vector<std::size_t> static_parts = Members(others);
  std::vector<physics::StaticBody> statics;
  for (std::size_t s : static_parts) {
    physics::StaticBody body;
    body.geometry = &m.assembly->geometry(s);
    body.X_WS = m.assembly->part(s).X_WP;
    // The initial overlap is forgiven by the simulator itself (forgive_initial_overlap).
    body.allowed_penetration = m.Allowed(part, s) - m.parts[part].tolerance;
    statics.push_back(body);
  }
  physics::PushOptions base;
  base.penetration_tolerance = m.parts[part].tolerance;
  base.step_length = 2 * m.parts[part].tolerance;
  base.max_steps = 40000;
  base.clearance = m.clearance;
  base.max_travel = 3 * m.diagonal;
  base.path_resolution = 0.01 * m.diagonal;
  base.cancelled = request.cancelled;
  base.sample_cache = &m.sample_cache;
  // A push that takes the part below the table fails whatever it does next: stop it there (the
  // base part's pushes into the table used to run until the part came out underneath).
  if (m.has_table) {
    base.forbidden = [&m, part](const Eigen::Isometry3d& X) { return m.BelowTable(part, X); };
  }
  // Pushes run in parallel batches of the machine's width, in a fixed order; the first success
  // in that order wins, and later batches are not run.
  const std::size_t width =
      static_cast<std::size_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  // One simulated push (a single one, or a chain's second leg from where the first stopped).
  const auto simulate = [&](const Eigen::Isometry3d& X_start, const Push& push, std::size_t k,
                            const char* what) {
    physics::PushOptions options = base;
    options.force_W = push.force;
    options.torque_W = push.torque;
    // A screw push commands one turn per `pitch` of travel; a thread it could follow has a
    // pitch of that order (2 mm for the M16 nut against 2.4 mm commanded). A fifth of it per
    // turn is the least headway that is still a screw and not a part spinning on an axle.
    if (!options.torque_W.isZero()) options.min_advance_per_turn = 0.2 * pitch;
    const Stopwatch clock;
    physics::PushResult r =
        physics::SimulatePush(m.assembly->geometry(part), X_start, statics, options);
    log::Debug(
        "push part {} with {} present, {} #{} (force {:.2f} {:.2f} {:.2f}{}): {} after {} "
        "steps, {:.1f} ms, {} lookups: {}",
        part, Count(others), what, k, push.force.x(), push.force.y(), push.force.z(),
        push.torque.isZero() ? "" : ", screw", physics::ToString(r.status), r.steps,
        clock.ElapsedMs(), r.sdf_lookups, r.message);
    return r;
  };
  const auto near_parts = [&](const physics::PushResult& r) {
    PartSet near = 0;
    for (std::size_t b : r.statics_touched) near |= Bit(static_parts[b]);
    return near;
  };
  const auto removed = [&](const physics::PushResult& r) {
    return r.status == physics::PushStatus::kRemoved && !r.path_W.empty() &&
           std::none_of(r.path_W.begin(), r.path_W.end(),
                        [&](const Eigen::Isometry3d& X) { return m.BelowTable(part, X); });
  };
  const auto settled = [](const physics::PushResult& r) {
    return r.status == physics::PushStatus::kStuck || r.status == physics::PushStatus::kStepLimit ||
           r.status == physics::PushStatus::kForbidden ||
           r.status == physics::PushStatus::kRemoved;  // removed below the table
  };
  const auto success = [&](std::vector<Eigen::Isometry3d> path, const Eigen::Vector3d& direction,
                           const Eigen::Vector3d& then_direction) {
    Removal removal;
    removal.feasible = true;
    removal.method = RemovalMethod::kPhysics;
    removal.direction_W = direction;
    removal.then_direction_W = then_direction;
    removal.path_W = std::move(path);
    removal.translation_sweeps = failure.translation_sweeps;
    removal.simulations = failure.simulations;
    removal.sweeps_skipped = failure.sweeps_skipped;
    removal.simulations_skipped = failure.simulations_skipped;
    removal.numerical_warnings = failure.numerical_warnings;
    return removal;
  };
  const auto cancelled_failure = [&failure] {
    failure.cancelled = true;
    return failure;
  };
  // The axis force pushes (pushes 0 .. axes.size() - 1) that ran, kept for the chains below.
  std::vector<std::optional<physics::PushResult>> singles(axes.size());
  // Pushes the memory knows to fail are left out; they could not have been the first success.
  std::vector<std::size_t> to_run;
  for (std::size_t k = 0; k < pushes.size(); ++k) {
    if (const auto known = memory ? memory->KnownFailure(part, num_sweeps + k, others)
                                  : std::nullopt) {
      ++failure.simulations_skipped;
      failure.blockers |= *known;
    } else {
      to_run.push_back(k);
    }
  }
  for (std::size_t begin = 0; begin < to_run.size(); begin += width) {
    const std::size_t end = std::min(to_run.size(), begin + width);
    std::vector<physics::PushResult> results(end - begin);
    if (request.cancelled && request.cancelled()) {
      failure.cancelled = true;
      break;
    }
    tbb::parallel_for(begin, end, [&](std::size_t j) {
      results[j - begin] = simulate(X_WP, pushes[to_run[j]], to_run[j], "push");
    });
    for (std::size_t j = begin; j < end; ++j) {
      const std::size_t k = to_run[j];
      physics::PushResult& r = results[j - begin];
      failure.simulations += 1;
      failure.numerical_warnings += r.numerical_warnings;
      if (r.status == physics::PushStatus::kCancelled) failure.cancelled = true;
      if (removed(r)) {
        return success(r.path_W, pushes[k].force.normalized(), Eigen::Vector3d::Zero());
      }
      // Every part the failed push came near could have been what stopped it: the simulator
      // says which ones it ever looked at.
      const PartSet near = near_parts(r);
      failure.blockers |= near;
      if (memory && settled(r)) memory->RecordFailure(part, num_sweeps + k, near);
      if (k < axes.size()) singles[k] = std::move(r);
    }
    if (failure.cancelled) break;
  }
  if (failure.cancelled || !m.options.chain_pushes ||
      m.options.directions != DirectionSet::kInertiaAxes) {
    return failure;
  }

  // 3. Chained pushes: a second push from where an axis force push stopped, along each push axis
  //    but the first push's own and its reverse. An L-shaped slot needs two straight moves in
  //    turn (along the run, then up the open leg); the diagonal push does both at once only where
  //    the part does not tilt and wedge on the way. Chains from the diagonal pushes too found
  //    nothing more on 105 corpus blueprints and cost 34 % more CPU time there. A chain
  //    starts only from a push that came to rest after moving the part a real distance (a tenth
  //    of its size), which a blocked part never does, so a state where the part cannot leave
  //    costs little more. A chain fails for good against the parts both legs touched; a first leg
  //    that cannot start a chain fails every chain from it against the parts it touched.
  const double min_travel = 0.1 * m.assembly->part(part).mesh.Diagonal();
  const std::size_t first_attempt = num_sweeps + pushes.size();
  const std::size_t num_axes = axes.size();
  struct Chain {
    std::size_t first, axis;
  };
  std::vector<std::size_t> firsts;  // axis pushes with at least one chain still unknown
  for (std::size_t k = 0; k < num_axes; ++k) {  // the first pushes are the plain axis forces
    for (std::size_t a = 0; a < num_axes; ++a) {
      if (!memory || !memory->KnownFailure(part, first_attempt + k * num_axes + a, others)) {
        firsts.push_back(k);
        break;
      }
    }
  }
  // First legs the memory skipped above: run again (deterministic, so the same answer) when a
  // chain from them is still unknown.
  std::vector<std::size_t> rerun;
  for (std::size_t k : firsts) {
    if (!singles[k]) rerun.push_back(k);
  }
  for (std::size_t begin = 0; begin < rerun.size(); begin += width) {
    const std::size_t end = std::min(rerun.size(), begin + width);
    if (request.cancelled && request.cancelled()) return cancelled_failure();
    tbb::parallel_for(begin, end, [&](std::size_t j) {
      singles[rerun[j]] = simulate(X_WP, pushes[rerun[j]], rerun[j], "first leg");
    });
    failure.simulations += static_cast<int>(end - begin);
  }
  std::vector<Chain> chains;
  for (std::size_t k : firsts) {
    const physics::PushResult& r = *singles[k];
    if (r.status == physics::PushStatus::kCancelled) return cancelled_failure();
    const Eigen::Vector3d f = pushes[k].force.normalized();
    const bool can_start =
        r.status == physics::PushStatus::kStuck && !r.path_W.empty() &&
        (r.path_W.back().translation() - X_WP.translation()).norm() >= min_travel;
    for (std::size_t a = 0; a < num_axes; ++a) {
      const std::size_t attempt = first_attempt + k * num_axes + a;
      if (const auto known = memory ? memory->KnownFailure(part, attempt, others) : std::nullopt) {
        failure.blockers |= *known;
        continue;
      }
      if (!can_start || std::abs(axes[a].dot(f)) > 0.9) {
        if (memory && settled(r)) memory->RecordFailure(part, attempt, near_parts(r));
        continue;
      }
      chains.push_back({k, a});
    }
  }
  for (std::size_t begin = 0; begin < chains.size(); begin += width) {
    const std::size_t end = std::min(chains.size(), begin + width);
    if (request.cancelled && request.cancelled()) return cancelled_failure();
    std::vector<physics::PushResult> results(end - begin);
    tbb::parallel_for(begin, end, [&](std::size_t j) {
      const Chain& c = chains[j];
      results[j - begin] = simulate(singles[c.first]->path_W.back(),
                                    {mass.volume * axes[c.axis], Eigen::Vector3d::Zero()},
                                    c.first * num_axes + c.axis, "chain");
    });
    for (std::size_t j = begin; j < end; ++j) {
      const Chain& c = chains[j];
      const physics::PushResult& first = *singles[c.first];
      const physics::PushResult& r = results[j - begin];
      failure.simulations += 1;
      failure.numerical_warnings += r.numerical_warnings;
      if (r.status == physics::PushStatus::kCancelled) return cancelled_failure();
      if (removed(r)) {
        std::vector<Eigen::Isometry3d> path = first.path_W;
        path.insert(path.end(), r.path_W.begin() + 1, r.path_W.end());
        return success(std::move(path), pushes[c.first].force.normalized(), axes[c.axis]);
      }
      const PartSet near = near_parts(first) | near_parts(r);
      failure.blockers |= near;
      if (memory && settled(r)) {
        memory->RecordFailure(part, first_attempt + c.first * num_axes + c.axis, near);
      }
    }
  }
  return failure;
}

}  // namespace assemble::disassembly
