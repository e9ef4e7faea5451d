#include "assemble/physics/push_simulator.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>

#include "assemble/common/error.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/sdf.h"

namespace assemble::physics {

const char* ToString(PushStatus status) {
  switch (status) {
    case PushStatus::kRemoved:
      return "removed";
    case PushStatus::kStuck:
      return "stuck";
    case PushStatus::kStepLimit:
      return "step limit";
    case PushStatus::kNumericalFailure:
      return "numerical failure";
    case PushStatus::kCancelled:
      return "cancelled";
    case PushStatus::kForbidden:
      return "forbidden";
  }
  return "unknown";
}

namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

constexpr int kCancelPollSteps = 16;     // steps between polls of PushOptions::cancelled
constexpr int kChunkSize = 32;           // samples per culling chunk (consecutive in Morton order)
constexpr int kMaxBackoffs = 6;          // step halvings before a step counts as blocked
constexpr double kSharpEdgeCos = 0.866;  // edges whose faces meet at more than 30° are sampled
constexpr double kBoundSafety = 0.9;     // fraction of a distance bound trusted for culling
constexpr double kMarginVoxels = 0.25;   // lookup error allowed for, in voxels of the field
constexpr double kMinGradient = 0.1;     // |∇φ| below this: direction unknown (deep, or a ridge)
constexpr double kStiffnessFactor = 4;   // one contact at tolerance / this balances the push
constexpr double kStallFraction = 0.5;   // stall: less than this × step_length over stall_steps
constexpr double kMinHeadway = 0.05;     // no headway: less than this share of the free advance
constexpr double kTurnAdvanceSteps = 2;  // no headway: advancing less than this × step_length
constexpr double kRestFraction = 1e-6;   // at rest: steps below this × step_length ...
constexpr int kRestSteps = 10;           // ... this many times in a row
constexpr double kStickCreep = 1e-5;     // a sticking contact creeps less than this × step_length
constexpr int kFrictionPasses = 4;       // stick/slip decisions per step
constexpr double kMaxTilt = 0.2;         // spin axes farther from the torque: bounding sphere

bool Finite(const Vector3d& v) { return v.allFinite(); }
bool Finite(const Isometry3d& X) { return X.matrix().allFinite(); }

// Distance from p to an axis-aligned box (0 inside).
double BoxDistance(const Eigen::AlignedBox3d& box, const Vector3d& p) {
  const Vector3d d = (box.min() - p).cwiseMax(p - box.max()).cwiseMax(Vector3d::Zero());
  return d.norm();
}

// Gap between two boxes along the axis where they are farthest apart (negative when they overlap
// on every axis).
double BoxGap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  const Vector3d gap = (a.min() - b.max()).cwiseMax(b.min() - a.max());
  return gap.maxCoeff();
}

// Largest displacement of a point within `radius` of the centre of mass when the centre moves by
// `dc` and the rotation changes by `dR`.
double DisplacementBound(const Vector3d& dc, const Matrix3d& dR, double radius) {
  const double angle = Eigen::AngleAxisd(dR).angle();
  return dc.norm() + 2.0 * std::sin(0.5 * std::min(angle, M_PI)) * radius;
}

// ---- contact samples ----

struct Chunk {
  int begin = 0;
  int end = 0;
  Vector3d center = Vector3d::Zero();
  double radius = 0;
};

// Points in a body frame, sorted along a Morton curve (coherent SDF lookups) and grouped into
// chunks with bounding spheres for culling.
struct SampleSet {
  std::vector<Vector3d> points;
  std::vector<Chunk> chunks;
};

std::uint32_t SpreadBits(std::uint32_t v) {  // 10 bits → every third bit
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

SampleSet MakeSampleSet(const std::vector<Vector3d>& points) {
  SampleSet set;
  if (points.empty()) return set;
  Eigen::AlignedBox3d box;
  for (const Vector3d& p : points) box.extend(p);
  const Vector3d extent = box.sizes().cwiseMax(Vector3d::Constant(1e-300));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vector3d u = ((points[i] - box.min()).cwiseQuotient(extent) * 1023.0)
                           .cwiseMax(Vector3d::Zero())
                           .cwiseMin(Vector3d::Constant(1023.0));
    const std::uint32_t code = SpreadBits(static_cast<std::uint32_t>(u.x())) |
                               (SpreadBits(static_cast<std::uint32_t>(u.y())) << 1) |
                               (SpreadBits(static_cast<std::uint32_t>(u.z())) << 2);
    keyed[i] = {code, static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  set.points.reserve(points.size());
  for (const auto& [code, index] : keyed) set.points.push_back(points[index]);
  const int n = static_cast<int>(set.points.size());
  for (int begin = 0; begin < n; begin += kChunkSize) {
    Chunk chunk;
    chunk.begin = begin;
    chunk.end = std::min(n, begin + kChunkSize);
    Eigen::AlignedBox3d chunk_box;
    for (int i = chunk.begin; i < chunk.end; ++i) chunk_box.extend(set.points[i]);
    chunk.center = chunk_box.center();
    for (int i = chunk.begin; i < chunk.end; ++i) {
      chunk.radius = std::max(chunk.radius, (set.points[i] - chunk.center).norm());
    }
    set.chunks.push_back(chunk);
  }
  return set;
}

// Points on the sharp edges (faces meeting at more than 30°) and their end vertices, about
// `spacing` apart, at most `cap` of them. Open edges (the cracks of real meshes) are not sampled.
std::vector<Vector3d> SharpFeaturePoints(const geometry::TriangleMesh& mesh, double spacing,
                                         std::size_t cap) {
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * mesh.num_faces());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3i& face = mesh.faces[f];
    for (int e = 0; e < 3; ++e) {
      const auto a = static_cast<std::uint64_t>(face[e]);
      const auto b = static_cast<std::uint64_t>(face[(e + 1) % 3]);
      edges.emplace_back((std::min(a, b) << 32) | std::max(a, b), static_cast<int>(f));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<char> sharp_vertex(mesh.num_vertices(), 0);
  std::vector<Vector3d> points;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 2) {
      const Vector3d n0 = mesh.FaceNormal(static_cast<std::size_t>(edges[i].second));
      const Vector3d n1 = mesh.FaceNormal(static_cast<std::size_t>(edges[i + 1].second));
      if (n0.squaredNorm() > 0.5 && n1.squaredNorm() > 0.5 && n0.dot(n1) < kSharpEdgeCos) {
        const auto a = static_cast<std::size_t>(edges[i].first >> 32);
        const auto b = static_cast<std::size_t>(edges[i].first & 0xffffffffu);
        sharp_vertex[a] = sharp_vertex[b] = 1;
        const Vector3d& pa = mesh.vertices[a];
        const Vector3d& pb = mesh.vertices[b];
        const int pieces = static_cast<int>(std::ceil((pb - pa).norm() / spacing));
        for (int k = 1; k < pieces; ++k) points.push_back(pa + (pb - pa) * (double(k) / pieces));
      }
    }
    i = j;
  }
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    if (sharp_vertex[v]) points.push_back(mesh.vertices[v]);
  }
  if (points.size() > cap && cap > 0) {  // thin out evenly along the list
    std::vector<Vector3d> kept;
    kept.reserve(cap);
    for (std::size_t k = 0; k < cap; ++k) kept.push_back(points[k * points.size() / cap]);
    points.swap(kept);
  }
  return points;
}

// Contact samples of one part (its frame): the 1024 even samples, then points on sharp features,
// then uniform samples, up to `target` in all (at least the 1024).
SampleSet ContactSamples(const geometry::PartGeometry& part, std::size_t target) {
  const geometry::TriangleMesh& mesh = part.part().mesh;
  std::vector<Vector3d> points = part.samples().points;
  const double area = mesh.SurfaceArea();
  const double spacing = std::sqrt(area / static_cast<double>(std::max<std::size_t>(target, 1)));
  if (spacing > 0 && points.size() < target) {
    const std::vector<Vector3d> features =
        SharpFeaturePoints(mesh, spacing, target - points.size());
    points.insert(points.end(), features.begin(), features.end());
  }
  if (points.size() < target) {
    const geometry::SurfaceSamples extra =
        geometry::SampleSurfaceUniform(mesh, target - points.size(), /*seed=*/0x9e3779b9);
    points.insert(points.end(), extra.points.begin(), extra.points.end());
  }
  return MakeSampleSet(points);
}

}  // namespace

struct ContactSampleCache::Impl {
  std::mutex mutex;
  std::map<std::pair<const geometry::PartGeometry*, std::size_t>, std::shared_ptr<const SampleSet>>
      sets;
};

ContactSampleCache::ContactSampleCache() : impl_(std::make_unique<Impl>()) {}
ContactSampleCache::~ContactSampleCache() = default;

namespace {

// ContactSamples through the cache when there is one (built outside the lock: two threads may
// build the same set at once, and the first stored wins; both are identical).
std::shared_ptr<const SampleSet> CachedContactSamples(const geometry::PartGeometry& part,
                                                      std::size_t target,
                                                      ContactSampleCache* cache) {
  if (cache == nullptr) return std::make_shared<const SampleSet>(ContactSamples(part, target));
  ContactSampleCache::Impl& impl = cache->impl();
  const auto key = std::make_pair(&part, target);
  {
    const std::lock_guard<std::mutex> lock(impl.mutex);
    if (auto it = impl.sets.find(key); it != impl.sets.end()) return it->second;
  }
  auto built = std::make_shared<const SampleSet>(ContactSamples(part, target));
  const std::lock_guard<std::mutex> lock(impl.mutex);
  return impl.sets.emplace(key, std::move(built)).first->second;
}

// ---- per-call simulation state ----

// How far the moving part can have moved since the start, summed over the accepted and the tried
// steps: a point at distance r from its centre of mass moved at most At(r).
struct Travel {
  double translation = 0;
  double rotation = 0;
  double At(double r) const { return translation + rotation * r; }
};

struct ContactPoint {
  Vector3d point_W;
  Vector3d normal_W;  // direction of the penalty force on the moving part
  double excess;      // penetration beyond what is allowed
};

// Culling bounds and overlap allowances of one sample set looked up in one field. A sample (or a
// chunk) needs a new lookup once travel.At(radius) reaches its key: until then it cannot have
// reached the other surface.
struct PairState {
  std::vector<double> key;
  std::vector<double> radius;  // bound on the distance from the centre of mass that matters
  std::vector<double> chunk_key;
  std::vector<double> chunk_radius;
  std::vector<double> baseline;  // forgiven depth beyond the body's allowed_penetration
  void Reset(const std::vector<double>& radii, const std::vector<double>& chunk_radii) {
    key.assign(radii.size(), 0.0);
    radius = radii;
    chunk_key.assign(chunk_radii.size(), 0.0);
    chunk_radius = chunk_radii;
    baseline.assign(radii.size(), 0.0);
  }
};

// An update found while evaluating a trial pose, applied only when the pose is accepted.
struct PendingUpdate {
  PairState* pair;
  int index;  // sample index, or -1 - chunk index for a chunk
  double key;
  double radius;
  double baseline;  // samples only; NaN: unchanged
};

struct StaticState {
  const StaticBody* body = nullptr;
  Isometry3d X_SW = Isometry3d::Identity();
  Eigen::AlignedBox3d box_S;  // bounds in its own frame
  Eigen::AlignedBox3d box_W;  // exact world bounds of its vertices
  double margin = 0;          // lookup error allowed for in culling (a fraction of a voxel)
  bool active = false;        // near the moving part; its pair states are live
  bool touched = false;  // some sample went deeper than allowed at a pose tried (trials included)
  std::unique_ptr<geometry::SignedDistanceField::Query> query;
  std::shared_ptr<const SampleSet> samples;  // its contact samples (static frame), on activation
  std::vector<Vector3d> samples_W;
  std::vector<Vector3d> chunk_centers_W;
  PairState moving_in_static;  // the moving part's samples in this body's field
  PairState static_in_moving;  // this body's samples in the moving part's field
};

struct Evaluation {
  std::vector<ContactPoint> contacts;
  std::vector<PendingUpdate> updates;
  std::vector<StaticState*> deactivated;
  double max_excess = 0;  // deepest penetration beyond what is allowed
  double max_depth = 0;   // deepest raw penetration
  int excess_count = 0;   // samples deeper than allowed
  int warnings = 0;
};

// The moving part, the static bodies and the sample-level culling state of one call.
class ContactModel {
 public:
  ContactModel(const geometry::PartGeometry& moving, const std::vector<StaticBody>& statics,
               int surface_samples, ContactSampleCache* cache)
      : moving_query_(moving.sdf()), surface_samples_(surface_samples), cache_(cache) {
    const geometry::MassProperties& mass = moving.mass_properties();
    mass_ = mass.volume;
    com_M_ = mass.center_of_mass;
    inertia_M_ = mass.inertia;
    inertia_M_inv_ = inertia_M_.inverse();
    box_M_ = moving.part().mesh.Bounds();
    vertices_ = &moving.part().mesh.vertices;
    for (const Vector3d& v : moving.part().mesh.vertices) {
      radius_ = std::max(radius_, (v - com_M_).norm());
    }
    moving_margin_ = kMarginVoxels * moving.sdf().voxel_size();
    moving_area_ = moving.part().mesh.SurfaceArea();
    moving_samples_ptr_ =
        CachedContactSamples(moving, static_cast<std::size_t>(surface_samples), cache_);
    const SampleSet& moving_samples = *moving_samples_ptr_;
    for (const Vector3d& p : moving_samples.points) {
      moving_radii_.push_back((p - com_M_).norm());
    }
    for (const Chunk& c : moving_samples.chunks) {
      moving_chunk_radii_.push_back((c.center - com_M_).norm() + c.radius);
    }
    statics_.resize(statics.size());
    for (std::size_t b = 0; b < statics.size(); ++b) {
      StaticState& s = statics_[b];
      s.body = &statics[b];
      s.X_SW = statics[b].X_WS.inverse();
      const geometry::TriangleMesh& mesh = statics[b].geometry->part().mesh;
      s.box_S = mesh.Bounds();
      for (const Vector3d& v : mesh.vertices) s.box_W.extend(statics[b].X_WS * v);
    }
  }

  double mass() const { return mass_; }
  double radius() const { return radius_; }
  const Vector3d& com_M() const { return com_M_; }
  const Matrix3d& inertia_M() const { return inertia_M_; }
  const Matrix3d& inertia_M_inv() const { return inertia_M_inv_; }
  const Eigen::AlignedBox3d& box_M() const { return box_M_; }
  const std::vector<Vector3d>& vertices() const { return *vertices_; }
  const std::vector<StaticState>& statics() const { return statics_; }
  std::int64_t lookups() const { return lookups_; }

  // Contacts at pose X_WM, reached after `travel`. Samples whose last bound shows they cannot
  // have reached a surface are skipped. `forgive`: this is the start pose, and overlap found
  // here (deeper than `overlap_threshold` beyond a body's allowance) is forgiven.
  Evaluation Evaluate(const Isometry3d& X_WM, const Travel& travel, bool forgive,
                      double overlap_threshold) {
    Evaluation eval;
    const Vector3d com_W = X_WM * com_M_;
    const Isometry3d X_MW = X_WM.inverse();
    for (StaticState& s : statics_) {
      const double sphere_gap = BoxDistance(s.box_W, com_W) - radius_;
      if (sphere_gap > s.margin + moving_margin_) {
        if (s.active) eval.deactivated.push_back(&s);
        continue;
      }
      if (!s.active) Activate(s);
      const std::size_t first_update = eval.updates.size();
      const int excess_before = eval.excess_count;
      EvaluateMovingInStatic(s, X_WM, travel, forgive, &eval);
      EvaluateStaticInMoving(s, X_WM, X_MW, com_W, travel, forgive, &eval);
      if (forgive) ForgiveOverlap(&eval, first_update, overlap_threshold);
      if (eval.excess_count > excess_before) s.touched = true;
    }
    return eval;
  }

  // Applies the updates of an accepted evaluation.
  static void Commit(const Evaluation& eval) {
    for (const PendingUpdate& u : eval.updates) {
      if (u.index >= 0) {
        u.pair->key[u.index] = u.key;
        u.pair->radius[u.index] = u.radius;
        if (!std::isnan(u.baseline)) u.pair->baseline[u.index] = u.baseline;
      } else {
        u.pair->chunk_key[-1 - u.index] = u.key;
        u.pair->chunk_radius[-1 - u.index] = u.radius;
      }
    }
    // A body the part has left loses its allowances; it starts afresh if it comes near again.
    for (StaticState* s : eval.deactivated) s->active = false;
  }

 private:
  void Activate(StaticState& s) {
    const geometry::PartGeometry& geometry = *s.body->geometry;
    if (!s.query) {
      s.query = std::make_unique<geometry::SignedDistanceField::Query>(geometry.sdf());
      s.margin = kMarginVoxels * geometry.sdf().voxel_size();
      // The same sample density as on the moving part.
      const double area = geometry.part().mesh.SurfaceArea();
      const double density = surface_samples_ / std::max(moving_area_, 1e-300);
      const double wanted = std::clamp(density * area, 1024.0, 16.0 * surface_samples_);
      s.samples = CachedContactSamples(geometry, static_cast<std::size_t>(wanted), cache_);
      s.samples_W.reserve(s.samples->points.size());
      for (const Vector3d& p : s.samples->points) s.samples_W.push_back(s.body->X_WS * p);
      for (const Chunk& c : s.samples->chunks) {
        s.chunk_centers_W.push_back(s.body->X_WS * c.center);
      }
    }
    s.moving_in_static.Reset(moving_radii_, moving_chunk_radii_);
    // Static samples start with the moving part's radius: any of its points may reach them.
    s.static_in_moving.Reset(std::vector<double>(s.samples->points.size(), radius_),
                             std::vector<double>(s.samples->chunks.size(), radius_));
    s.active = true;
  }

  // Looks one sample up (point p_F in the field's frame F; `radius` bounds the distance from the
  // centre of mass that matters for it, or is negative for a static sample, whose radius follows
  // from its distance). Queues its new key and allowance and appends a contact when it penetrates
  // beyond what is allowed. Returns the queued update.
  const PendingUpdate& Sample(const geometry::SignedDistanceField::Query& query,
                              const Vector3d& p_F, double box_distance, double margin,
                              double allowed, PairState* pair, int index, const Travel& travel,
                              double radius, double com_distance, const Isometry3d& X_WF,
                              double normal_sign, bool measure_baseline, Evaluation* eval) {
    ++lookups_;
    const geometry::SdfSample q = query.Evaluate(p_F);
    if (!std::isfinite(q.distance) || !Finite(q.gradient)) {
      ++eval->warnings;
      Queue(pair, index, travel, 0.0, radius, com_distance,
            std::numeric_limits<double>::quiet_NaN(), eval);
      return eval->updates.back();
    }
    if (q.distance >= 0) {
      const double budget =
          kBoundSafety * std::max(0.0, std::max(q.distance, box_distance) - margin);
      Queue(pair, index, travel, budget, radius, com_distance, 0.0, eval);
      return eval->updates.back();
    }
    const double depth = -q.distance;
    eval->max_depth = std::max(eval->max_depth, depth);
    const double baseline =
        measure_baseline ? std::max(0.0, depth - allowed) : pair->baseline[index];
    // The allowance stays until the sample is out (it lapses on a lookup outside the surface).
    Queue(pair, index, travel, 0.0, radius, com_distance, baseline, eval);
    const double excess = depth - allowed - baseline;
    if (excess > 0) {
      ++eval->excess_count;
      eval->max_excess = std::max(eval->max_excess, excess);
      const double g = q.gradient.norm();
      if (g > kMinGradient) {  // else deep inside, or on a ridge: no usable direction
        eval->contacts.push_back(
            {X_WF * p_F, normal_sign * (X_WF.linear() * q.gradient) / g, excess});
      }
    }
    return eval->updates[eval->updates.size() - 1];
  }

  // Queues the bound of a sample found at least `budget` from the other surface.
  void Queue(PairState* pair, int index, const Travel& travel, double budget, double radius,
             double com_distance, double baseline, Evaluation* eval) const {
    // A static sample can only be reached by points of the moving part at most its distance from
    // the centre of mass plus the budget away from it.
    if (radius < 0) radius = std::min(radius_, com_distance + budget);
    eval->updates.push_back({pair, index, travel.At(radius) + budget, radius, baseline});
  }

  // At the start pose, the samples of one static body (and of the moving part in it) found deeper
  // than `threshold` beyond the body's allowance are in the modelled overlap: each may go as deep
  // as the deepest of them, until it is found outside. Shallower ones keep their own depth.
  static void ForgiveOverlap(Evaluation* eval, std::size_t first_update, double threshold) {
    double deepest = 0;
    for (std::size_t u = first_update; u < eval->updates.size(); ++u) {
      const PendingUpdate& update = eval->updates[u];
      if (update.index >= 0 && !std::isnan(update.baseline)) {
        deepest = std::max(deepest, update.baseline);
      }
    }
    for (std::size_t u = first_update; u < eval->updates.size(); ++u) {
      PendingUpdate& update = eval->updates[u];
      if (update.index >= 0 && update.baseline > threshold) update.baseline = deepest;
    }
  }

  // A chunk found clear of the other body: one key for all its members, whose allowances lapse.
  static void CullChunk(PairState* pair, const Chunk& chunk, int c, double key, double radius,
                        Evaluation* eval) {
    eval->updates.push_back({pair, -1 - c, key, radius, 0.0});
    for (int i = chunk.begin; i < chunk.end; ++i) {
      if (pair->baseline[i] != 0) {
        eval->updates.push_back({pair, i, pair->key[i], pair->radius[i], 0.0});
      }
    }
  }

  // The samples of a chunk that need a new lookup (travel.At(radius) has reached their key),
  // in order, into `due`; the others only fold their key into *chunk_key (and their radius into
  // *chunk_radius). A separate pass with no calls in it, so that the accumulators stay in
  // registers: in the loop that also looks samples up, the calls forced them through memory and
  // this scan was about a tenth of all the simulator's time. `due` holds kChunkSize entries,
  // the most a chunk has (MakeSampleSet).
  static int DueSamples(const PairState& pair, const Chunk& chunk, const Travel& travel, int* due,
                        double* chunk_key, double* chunk_radius = nullptr) {
    const double* key = pair.key.data();
    const double* radius = pair.radius.data();
    double min_key = *chunk_key;
    double max_radius = chunk_radius ? *chunk_radius : 0.0;
    int num_due = 0;
    for (int i = chunk.begin; i < chunk.end; ++i) {
      if (travel.At(radius[i]) < key[i]) {
        min_key = std::min(min_key, key[i]);
        max_radius = std::max(max_radius, radius[i]);
      } else {
        due[num_due++] = i;
      }
    }
    *chunk_key = min_key;
    if (chunk_radius) *chunk_radius = max_radius;
    return num_due;
  }

  void EvaluateMovingInStatic(StaticState& s, const Isometry3d& X_WM, const Travel& travel,
                              bool measure_baseline, Evaluation* eval) {
    PairState& pair = s.moving_in_static;
    const Isometry3d X_SM = s.X_SW * X_WM;
    const double allowed = s.body->allowed_penetration;
    const SampleSet& moving_samples = *moving_samples_ptr_;
    for (std::size_t c = 0; c < moving_samples.chunks.size(); ++c) {
      if (travel.At(pair.chunk_radius[c]) < pair.chunk_key[c]) continue;
      const Chunk& chunk = moving_samples.chunks[c];
      const double chunk_gap = BoxDistance(s.box_S, X_SM * chunk.center) - chunk.radius;
      if (chunk_gap > s.margin) {
        const double r = pair.chunk_radius[c];
        CullChunk(&pair, chunk, static_cast<int>(c),
                  travel.At(r) + kBoundSafety * (chunk_gap - s.margin), r, eval);
        continue;
      }
      double chunk_key = std::numeric_limits<double>::infinity();
      int due[kChunkSize];
      const int num_due = DueSamples(pair, chunk, travel, due, &chunk_key);
      for (int j = 0; j < num_due; ++j) {
        const int i = due[j];
        const double r = pair.radius[i];
        const Vector3d p_S = X_SM * moving_samples.points[i];
        const double box_distance = BoxDistance(s.box_S, p_S);
        if (box_distance > s.margin) {
          const double key = travel.At(r) + kBoundSafety * (box_distance - s.margin);
          eval->updates.push_back({&pair, i, key, r, 0.0});
          chunk_key = std::min(chunk_key, key);
        } else {
          chunk_key =
              std::min(chunk_key, Sample(*s.query, p_S, box_distance, s.margin, allowed, &pair, i,
                                         travel, r, 0.0, s.body->X_WS, 1.0, measure_baseline, eval)
                                      .key);
        }
      }
      eval->updates.push_back(
          {&pair, -1 - static_cast<int>(c), chunk_key, pair.chunk_radius[c], 0.0});
    }
  }

  void EvaluateStaticInMoving(StaticState& s, const Isometry3d& X_WM, const Isometry3d& X_MW,
                              const Vector3d& com_W, const Travel& travel, bool measure_baseline,
                              Evaluation* eval) {
    PairState& pair = s.static_in_moving;
    const double allowed = s.body->allowed_penetration;
    const SampleSet& static_samples = *s.samples;
    for (std::size_t c = 0; c < static_samples.chunks.size(); ++c) {
      if (travel.At(pair.chunk_radius[c]) < pair.chunk_key[c]) continue;
      const Chunk& chunk = static_samples.chunks[c];
      // Clear of the moving part's bounding sphere, or else of its box.
      const double centre_distance = (s.chunk_centers_W[c] - com_W).norm();
      double chunk_gap = centre_distance - chunk.radius - radius_;
      if (chunk_gap <= moving_margin_) {
        chunk_gap = BoxDistance(box_M_, X_MW * s.chunk_centers_W[c]) - chunk.radius;
      }
      if (chunk_gap > moving_margin_) {
        const double budget = kBoundSafety * (chunk_gap - moving_margin_);
        const double r = std::min(radius_, centre_distance + chunk.radius + budget);
        CullChunk(&pair, chunk, static_cast<int>(c), travel.At(r) + budget, r, eval);
        continue;
      }
      double chunk_key = std::numeric_limits<double>::infinity();
      double chunk_radius = 0;
      int due[kChunkSize];
      const int num_due = DueSamples(pair, chunk, travel, due, &chunk_key, &chunk_radius);
      for (int j = 0; j < num_due; ++j) {
        const int i = due[j];
        const double com_distance = (s.samples_W[i] - com_W).norm();
        const Vector3d p_M = X_MW * s.samples_W[i];
        const double box_distance = BoxDistance(box_M_, p_M);
        const PendingUpdate* update;
        if (box_distance > moving_margin_) {
          Queue(&pair, i, travel, kBoundSafety * (box_distance - moving_margin_), -1.0,
                com_distance, 0.0, eval);
          update = &eval->updates.back();
        } else {
          // The force on the moving part points into it: against its own field's gradient.
          update = &Sample(moving_query_, p_M, box_distance, moving_margin_, allowed, &pair, i,
                           travel, -1.0, com_distance, X_WM, -1.0, measure_baseline, eval);
        }
        chunk_key = std::min(chunk_key, update->key);
        chunk_radius = std::max(chunk_radius, update->radius);
      }
      eval->updates.push_back({&pair, -1 - static_cast<int>(c), chunk_key, chunk_radius, 0.0});
    }
  }

  geometry::SignedDistanceField::Query moving_query_;
  int surface_samples_;
  double mass_ = 0;
  Vector3d com_M_ = Vector3d::Zero();
  Matrix3d inertia_M_ = Matrix3d::Identity();
  Matrix3d inertia_M_inv_ = Matrix3d::Identity();
  Eigen::AlignedBox3d box_M_;
  const std::vector<Vector3d>* vertices_ = nullptr;
  double radius_ = 0;
  double moving_margin_ = 0;
  double moving_area_ = 0;
  ContactSampleCache* cache_;
  std::shared_ptr<const SampleSet> moving_samples_ptr_;
  std::vector<double> moving_radii_;
  std::vector<double> moving_chunk_radii_;
  std::vector<StaticState> statics_;
  std::int64_t lookups_ = 0;
};

// True when the ray o + t d (t >= 0) meets the box.
bool RayHitsBox(const Eigen::AlignedBox3d& box, const Vector3d& o, const Vector3d& d) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-300) {
      if (o[k] < box.min()[k] || o[k] > box.max()[k]) return false;
      continue;
    }
    double ta = (box.min()[k] - o[k]) / d[k];
    double tb = (box.max()[k] - o[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Removal: once the part touches nothing, its overdamped motion is a straight translation along
// the applied force (plus a rotation when there is a torque). It is removed when that motion can
// never bring it within `clearance` of a static part's world box: the box (or, when it turns, a
// rotation-invariant bound around it) swept along the force misses every static box.
class RemovalTest {
 public:
  RemovalTest(const ContactModel& model, const Vector3d& force_W, const Vector3d& torque_W,
              double clearance)
      : model_(model), torque_W_(torque_W), clearance_(clearance) {
    if (force_W.norm() > 0) direction_ = force_W.normalized();
    const Eigen::SelfAdjointEigenSolver<Matrix3d> principal(model.inertia_M());
    moments_ = principal.eigenvalues();  // ascending
    axes_ = principal.eigenvectors();
  }

  bool Removed(const Isometry3d& X_WM) {
    const Eigen::AlignedBox3d box = geometry::TransformedBox(model_.box_M(), X_WM);
    for (const StaticState& s : model_.statics()) {
      if (!(BoxGap(box, s.box_W) >= clearance_)) return false;
    }
    // The region the part can sweep while it turns, as a centre and box half-extents.
    Vector3d centre = box.center();
    Vector3d half = 0.5 * box.sizes();
    if (torque_W_.norm() > 0) {
      const Vector3d com_W = X_WM * model_.com_M();
      const Vector3d axis_W = torque_W_.normalized();
      const std::optional<Spin> spin = SpinBound(X_WM.linear().transpose() * axis_W);
      if (spin) {
        // Within the cylinder about the torque's axis through the centre of mass that holds the
        // part's own cylinder about its spin axis, tilted by up to spin->tilt.
        const Cylinder& c = *spin->cylinder;
        const double rho = c.rho + std::max(-c.h_min, c.h_max) * spin->tilt;
        const double h_min = c.h_min - c.rho * spin->tilt;
        const double h_max = c.h_max + c.rho * spin->tilt;
        centre = com_W + axis_W * 0.5 * (h_max + h_min);
        for (int k = 0; k < 3; ++k) {
          half[k] = 0.5 * (h_max - h_min) * std::abs(axis_W[k]) +
                    rho * std::sqrt(std::max(0.0, 1.0 - axis_W[k] * axis_W[k]));
        }
      } else {
        centre = com_W;
        half = Vector3d::Constant(model_.radius());
      }
    }
    for (const StaticState& s : model_.statics()) {
      const Vector3d grow = half + Vector3d::Constant(clearance_);
      const Eigen::AlignedBox3d expanded(s.box_W.min() - grow, s.box_W.max() + grow);
      if (RayHitsBox(expanded, centre, direction_)) return false;
    }
    return true;
  }

 private:
  // The part's extent about an axis through its centre of mass (part frame).
  struct Cylinder {
    Vector3d axis_M;
    double rho = 0, h_min = 0, h_max = 0;
  };
  struct Spin {
    const Cylinder* cylinder;
    double tilt;  // bound on the angle between the cylinder's axis and the torque's, ever
  };

  // Free overdamped spinning under a constant torque: ω = I_W⁻¹ τ. When the torque is near a
  // principal axis e_k of extreme moment, the part's e_k stays in a cone around the torque (the
  // linearised motion of the torque in the part frame is an ellipse around e_k, of axis ratio
  // sqrt(|a| / |b|) with a = 1/I_k - 1/I_j, b = 1/I_i - 1/I_k); about an intermediate axis, or a
  // degenerate one, it does not, and nullopt sends the caller to the bounding sphere.
  std::optional<Spin> SpinBound(const Vector3d& torque_M) {
    const double alike = 1e-6 * moments_[2];
    if (moments_[2] - moments_[0] < alike) {  // like a sphere: turns about the torque itself
      return Spin{&CylinderAbout(torque_M), 0.0};
    }
    int k = 0;
    for (int n = 1; n < 3; ++n) {
      if (std::abs(axes_.col(n).dot(torque_M)) > std::abs(axes_.col(k).dot(torque_M))) k = n;
    }
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    const double a = 1 / moments_[k] - 1 / moments_[j];
    const double b = 1 / moments_[i] - 1 / moments_[k];
    const double small = 1e-6 / moments_[0];
    if (!(a * b < 0) || std::min(std::abs(a), std::abs(b)) < small) return std::nullopt;
    const Vector3d e =
        axes_.col(k).dot(torque_M) >= 0 ? Vector3d(axes_.col(k)) : Vector3d(-axes_.col(k));
    const double angle = std::acos(std::clamp(e.dot(torque_M), -1.0, 1.0));
    const double tilt =
        angle * std::sqrt(std::max(std::abs(a), std::abs(b)) / std::min(std::abs(a), std::abs(b)));
    if (!(tilt < kMaxTilt)) return std::nullopt;
    return Spin{&CylinderAbout(e), tilt};
  }

  const Cylinder& CylinderAbout(const Vector3d& axis_M) {
    if (!cylinder_ || (cylinder_->axis_M - axis_M).norm() > 1e-9) {
      Cylinder c;
      c.axis_M = axis_M;
      c.h_min = std::numeric_limits<double>::infinity();
      c.h_max = -c.h_min;
      for (const Vector3d& v : model_.vertices()) {
        const Vector3d r = v - model_.com_M();
        const double h = r.dot(axis_M);
        c.h_min = std::min(c.h_min, h);
        c.h_max = std::max(c.h_max, h);
        c.rho = std::max(c.rho, (r - h * axis_M).norm());
      }
      cylinder_ = c;
    }
    return *cylinder_;
  }

  const ContactModel& model_;
  Vector3d torque_W_;
  double clearance_;
  Vector3d direction_ = Vector3d::Zero();
  Vector3d moments_ = Vector3d::Zero();
  Matrix3d axes_ = Matrix3d::Identity();
  std::optional<Cylinder> cylinder_;
};

// Regularised Coulomb friction in the linearly implicit step. A sticking contact is a stiff
// tangential damper (force -c u_t with c = mu N / creep, so it creeps less than `creep` per step),
// a sliding one the force -mu N along its sliding direction, N being its penalty force. A few
// fixed-point passes, from the frictionless step `dx0`, decide which contacts slide.
Vector6d FrictionStep(const std::vector<ContactPoint>& contacts, const Vector3d& com_W,
                      const Matrix6d& A, const Vector6d& wrench, const Vector6d& dx0,
                      double stiffness, double mu, double creep) {
  struct State {
    Eigen::Matrix<double, 3, 6> J;  // twist → displacement of the contact point
    Matrix3d P;                     // projection onto the tangent plane
    double normal_force;
    bool sliding = false;
    Vector3d direction = Vector3d::Zero();
  };
  std::vector<State> states;
  states.reserve(contacts.size());
  for (const ContactPoint& c : contacts) {
    State st;
    const Vector3d r = c.point_W - com_W;
    Matrix3d r_cross;  // r_cross * w = r × w
    r_cross << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    st.J << -r_cross, Matrix3d::Identity();
    st.P = Matrix3d::Identity() - c.normal_W * c.normal_W.transpose();
    st.normal_force = stiffness * c.excess;
    if (st.normal_force > 0) states.push_back(st);
  }
  Vector6d dx = dx0;
  for (int pass = 0; pass < kFrictionPasses; ++pass) {
    Matrix6d A_f = A;
    Vector6d rhs = wrench;
    for (const State& st : states) {
      if (st.sliding) {
        rhs -= mu * st.normal_force * st.J.transpose() * st.direction;
      } else {
        A_f += (mu * st.normal_force / creep) * st.J.transpose() * st.P * st.J;
      }
    }
    dx = A_f.ldlt().solve(rhs);
    bool changed = false;
    for (State& st : states) {
      const Vector3d u_t = st.P * (st.J * dx);
      const double slip = u_t.norm();
      if (!st.sliding && slip > creep) {
        st.sliding = true;
        st.direction = u_t / slip;
        changed = true;
      } else if (st.sliding && u_t.dot(st.direction) <= 0) {
        st.sliding = false;  // friction would reverse it: it sticks
        changed = true;
      } else if (st.sliding && slip > 0) {
        st.direction = u_t / slip;
      }
    }
    if (!changed) break;
  }
  return dx;
}

// Options with every derived length filled in.
struct Resolved {
  double tolerance, step, clearance, max_travel, path_resolution;
};

// Checks a length option: NaN or infinite → a message for kNumericalFailure; negative → throws.
std::optional<std::string> CheckLength(const char* name, double value) {
  if (!std::isfinite(value)) return fmt::format("PushOptions::{} is not finite ({})", name, value);
  ASSEMBLE_THROW_UNLESS(value >= 0, "SimulatePush: PushOptions::{} is negative ({})", name, value);
  return std::nullopt;
}

Isometry3d ApplyTwist(const Isometry3d& X_WM, const Vector3d& com_M, const Vector6d& dx) {
  const Vector3d com_W = X_WM * com_M + dx.tail<3>();
  const Vector3d dtheta = dx.head<3>();
  const double angle = dtheta.norm();
  Matrix3d R = X_WM.linear();
  if (angle > 0) R = Eigen::AngleAxisd(angle, dtheta / angle).toRotationMatrix() * R;
  R = Eigen::Quaterniond(R).normalized().toRotationMatrix();  // re-orthonormalise
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R;
  X.translation() = com_W - R * com_M;
  return X;
}

// Largest displacement of a point of the part (within `radius` of its centre of mass) between
// two poses.
double PoseDistance(const Isometry3d& A, const Isometry3d& B, const Vector3d& com_M,
                    double radius) {
  return DisplacementBound(B * com_M - A * com_M, B.linear() * A.linear().transpose(), radius);
}

}  // namespace

PushResult SimulatePush(const geometry::PartGeometry& moving, const Eigen::Isometry3d& X_WM_start,
                        const std::vector<StaticBody>& statics, const PushOptions& options) {
  PushResult result;
  auto fail = [&result](std::string message) {
    result.status = PushStatus::kNumericalFailure;
    ++result.numerical_warnings;
    result.message = std::move(message);
    return result;
  };
  for (std::size_t b = 0; b < statics.size(); ++b) {
    ASSEMBLE_THROW_UNLESS(statics[b].geometry != nullptr,
                          "SimulatePush: static body {} has no geometry", b);
  }
  ASSEMBLE_THROW_UNLESS(
      options.max_steps > 0 && options.stall_steps > 0 && options.surface_samples > 0,
      "SimulatePush: max_steps ({}), stall_steps ({}) and surface_samples ({}) "
      "must be positive",
      options.max_steps, options.stall_steps, options.surface_samples);
  if (!Finite(X_WM_start)) return fail("the start pose is not finite");
  result.path_W.push_back(X_WM_start);
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"penetration_tolerance", options.penetration_tolerance},
        {"step_length", options.step_length},
        {"clearance", options.clearance},
        {"max_travel", options.max_travel},
        {"friction", options.friction},
        {"path_resolution", options.path_resolution}}) {
    if (auto problem = CheckLength(name, value)) return fail(*problem);
  }
  for (std::size_t b = 0; b < statics.size(); ++b) {
    if (!Finite(statics[b].X_WS) || !std::isfinite(statics[b].allowed_penetration)) {
      return fail(fmt::format("static body {} has a non-finite pose or allowance", b));
    }
    ASSEMBLE_THROW_UNLESS(statics[b].allowed_penetration >= 0,
                          "SimulatePush: static body {} has a negative allowed_penetration", b);
  }
  const Vector3d force_W = options.force_W;
  const Vector3d torque_W = options.torque_W;
  if (!Finite(force_W) || !Finite(torque_W)) {
    return fail(fmt::format("the applied wrench is not finite (force {} {} {}, torque {} {} {})",
                            force_W.x(), force_W.y(), force_W.z(), torque_W.x(), torque_W.y(),
                            torque_W.z()));
  }

  ContactModel model(moving, statics, options.surface_samples, options.sample_cache);
  const double m = model.mass();
  const double radius = model.radius();
  const Vector3d& com_M = model.com_M();
  if (!(m > 0) || !(radius > 0) || !model.inertia_M_inv().allFinite()) {
    return fail("the moving part has no usable mass properties");
  }

  // Derived options.
  const double diagonal = moving.part().mesh.Diagonal();
  Resolved opt{};
  opt.tolerance =
      options.penetration_tolerance > 0 ? options.penetration_tolerance : 1e-3 * diagonal;
  opt.step = options.step_length > 0 ? options.step_length : 2 * opt.tolerance;
  opt.clearance = options.clearance > 0 ? options.clearance : 2 * opt.tolerance;
  opt.path_resolution = options.path_resolution > 0 ? options.path_resolution : 2 * opt.step;
  if (options.max_travel > 0) {
    opt.max_travel = options.max_travel;
  } else {
    Eigen::AlignedBox3d all = geometry::TransformedBox(model.box_M(), X_WM_start);
    for (const StaticState& s : model.statics()) all.extend(s.box_W);
    opt.max_travel = 2 * all.diagonal().norm();
  }

  const double force_norm = force_W.norm();
  const double torque_norm = torque_W.norm();
  if (force_norm == 0 && torque_norm == 0) {
    result.status = PushStatus::kStuck;
    result.message = "no applied force or torque";
    return result;
  }
  // Penalty stiffness: one contact at a quarter of the tolerance balances the applied wrench, its
  // torque counted as a force at the smallest radius of gyration.
  const Eigen::SelfAdjointEigenSolver<Matrix3d> principal(model.inertia_M());
  const double gyration = std::sqrt(std::max(principal.eigenvalues()[0], 0.0) / m);
  const double force_scale =
      std::hypot(force_norm, torque_norm / std::max(gyration, 1e-3 * radius));
  const double stiffness = kStiffnessFactor * force_scale / opt.tolerance;

  RemovalTest removal(model, force_W, torque_W, opt.clearance);
  auto removed = [&](const Isometry3d& X) { return removal.Removed(X); };

  Isometry3d X = X_WM_start;
  Travel travel;
  Evaluation current = model.Evaluate(X, travel, options.forgive_initial_overlap, 0.0);
  ContactModel::Commit(current);
  result.numerical_warnings += current.warnings;
  result.initial_penetration = current.max_depth;
  result.max_penetration = current.max_excess;
  const Vector3d com_start = X * com_M;

  std::vector<Isometry3d> history(static_cast<std::size_t>(options.stall_steps));
  history[0] = X;
  Isometry3d X_recorded = X;
  Isometry3d X_previous = X;
  bool current_recorded = true;  // X is the last pose of path_W
  int resting_steps = 0;

  auto finish = [&](PushStatus status, std::string message) {
    if (!current_recorded) result.path_W.push_back(X);
    result.sdf_lookups = model.lookups();
    for (std::size_t b = 0; b < model.statics().size(); ++b) {
      if (model.statics()[b].touched) result.statics_touched.push_back(b);
    }
    result.status = status;
    result.message = std::move(message);
    return result;
  };

  if (removed(X)) return finish(PushStatus::kRemoved, "already clear at the start");
  // Turning in place: a screw torque can spin a part on an axle for ever, or drive it along at a
  // crawl. After every full turn the centre of mass must have advanced min_advance_per_turn.
  const double min_advance_per_turn =
      std::max(kTurnAdvanceSteps * opt.step, options.min_advance_per_turn);
  Vector3d com_checkpoint = com_start;
  double rotation_checkpoint = 0;
  // Creeping or jittering: every full turn's worth of steps (a point at the part's radius moving
  // 2π radius), the centre of mass must have made headway: a pure push a share of what it makes
  // when free (turn_steps × step), a push with a torque min_advance_per_turn for each turn it
  // turned in that window (a thread's pitch, not the commanded ratio, sets a screw's headway).
  const int turn_steps =
      std::max(options.stall_steps, static_cast<int>(std::ceil(2 * M_PI * radius / opt.step)));
  const double min_window_advance = std::max(
      kTurnAdvanceSteps * opt.step, torque_norm > 0 ? 0.0 : kMinHeadway * turn_steps * opt.step);
  Vector3d com_window_start = com_start;
  double window_rotation_start = 0;
  // A screw push's window is a quarter of that: the headway it needs is per turn turned, so a
  // quarter turn of a thread makes a quarter of it, and a part spinning in place on an axle (a
  // gear on its shaft; the oracle does not screw solids of revolution about their axis at all)
  // is stopped four times sooner.
  const int window_steps =
      torque_norm > 0 ? std::max(options.stall_steps, turn_steps / 4) : turn_steps;

  while (true) {
    if (options.cancelled && result.steps % kCancelPollSteps == 0 && options.cancelled()) {
      return finish(PushStatus::kCancelled, fmt::format("cancelled after {} steps", result.steps));
    }
    if (result.steps >= options.max_steps) {
      return finish(
          PushStatus::kStepLimit,
          fmt::format("still moving after {} steps (centre of mass {:.4g} from the "
                      "start, turned {:.3g} rad in all)",
                      options.max_steps, (X * com_M - com_start).norm(), travel.rotation));
    }
    // Wrench about the centre of mass and contact stiffness, in the world frame.
    const Matrix3d R = X.linear();
    const Vector3d com_W = X * com_M;
    Vector6d wrench;
    wrench << torque_W, force_W;
    Matrix6d K = Matrix6d::Zero();
    for (const ContactPoint& c : current.contacts) {
      Vector6d g;
      g << (c.point_W - com_W).cross(c.normal_W), c.normal_W;
      wrench += stiffness * c.excess * g;
      K.noalias() += stiffness * g * g.transpose();
    }
    if (!wrench.allFinite() || !K.allFinite()) {
      ++result.numerical_warnings;
      return finish(PushStatus::kNumericalFailure,
                    fmt::format("non-finite contact wrench at step {}", result.steps));
    }
    // Linearly implicit overdamped step: (λ M + K) Δx = wrench, with λ such that the applied
    // wrench alone would move the fastest point by one step length.
    const Matrix3d inertia_W = R * model.inertia_M() * R.transpose();
    const Matrix3d inertia_W_inv = R * model.inertia_M_inv() * R.transpose();
    const double free_speed = force_norm / m + (inertia_W_inv * torque_W).norm() * radius;
    const double lambda = free_speed / opt.step;
    Matrix6d A = K;
    A.topLeftCorner<3, 3>() += lambda * inertia_W;
    A.bottomRightCorner<3, 3>() += lambda * m * Matrix3d::Identity();
    const Eigen::LDLT<Matrix6d> solver(A);
    Vector6d dx = solver.solve(wrench);
    if (options.friction > 0 && !current.contacts.empty() && dx.allFinite()) {
      dx = FrictionStep(current.contacts, com_W, A, wrench, dx, stiffness, options.friction,
                        kStickCreep * opt.step);
    }
    if (!dx.allFinite()) {
      ++result.numerical_warnings;
      return finish(PushStatus::kNumericalFailure,
                    fmt::format("non-finite step at step {}", result.steps));
    }
    double bound = dx.tail<3>().norm() + dx.head<3>().norm() * radius;
    if (bound > opt.step) {
      dx *= opt.step / bound;
      bound = opt.step;
    }
    if (!(bound > 0)) return finish(PushStatus::kStuck, "in equilibrium");
    // At rest: steps that shrink to nothing mean the contacts balance the applied wrench.
    resting_steps = bound < kRestFraction * opt.step ? resting_steps + 1 : 0;
    if (resting_steps >= kRestSteps) {
      return finish(
          PushStatus::kStuck,
          fmt::format("at rest after {} steps: the contacts balance the push", result.steps));
    }
    // Trial step, halved while it ends too deep (unless it is no deeper than where it starts).
    bool accepted = false;
    Isometry3d X_trial;
    Evaluation trial;
    for (int attempt = 0; attempt <= kMaxBackoffs; ++attempt) {
      X_trial = ApplyTwist(X, com_M, dx);
      if (!Finite(X_trial)) {
        ++result.numerical_warnings;
        return finish(PushStatus::kNumericalFailure,
                      fmt::format("non-finite pose at step {}", result.steps));
      }
      const Travel trial_travel{travel.translation + dx.tail<3>().norm(),
                                travel.rotation + dx.head<3>().norm()};
      trial = model.Evaluate(X_trial, trial_travel, false, 0.0);
      result.numerical_warnings += trial.warnings;
      if (trial.max_excess <= opt.tolerance || trial.max_excess <= current.max_excess) {
        accepted = true;
        break;
      }
      ++result.rejected_steps;
      dx *= 0.5;
      bound *= 0.5;
    }
    if (!accepted) {
      return finish(PushStatus::kStuck,
                    fmt::format("blocked at step {}: even a 1/{} step penetrates {:.3g} deep "
                                "(tolerance {:.3g})",
                                result.steps, 1 << kMaxBackoffs, trial.max_excess, opt.tolerance));
    }
    ContactModel::Commit(trial);
    travel.translation += dx.tail<3>().norm();
    travel.rotation += dx.head<3>().norm();
    X_previous = X;
    X = X_trial;
    current = std::move(trial);
    ++result.steps;
    result.max_penetration = std::max(result.max_penetration, current.max_excess);

    // Path: once the current pose is too far from the last record, record the previous one (and
    // the current one too if a single step is that long).
    const bool previous_recorded = current_recorded;
    current_recorded = false;
    if (PoseDistance(X_recorded, X, com_M, radius) > opt.path_resolution) {
      if (!previous_recorded) {
        result.path_W.push_back(X_previous);
        X_recorded = X_previous;
      }
      if (PoseDistance(X_recorded, X, com_M, radius) > opt.path_resolution) {
        result.path_W.push_back(X);
        X_recorded = X;
        current_recorded = true;
      }
    }

    if (options.forbidden && options.forbidden(X)) {
      return finish(PushStatus::kForbidden,
                    fmt::format("reached a forbidden pose after {} steps", result.steps));
    }
    if (removed(X)) {
      return finish(PushStatus::kRemoved,
                    fmt::format("removed after {} steps, centre of mass moved {:.4g}", result.steps,
                                (X * com_M - com_start).norm()));
    }
    const double distance = (X * com_M - com_start).norm();
    if (distance > opt.max_travel) {
      return finish(PushStatus::kStepLimit,
                    fmt::format("centre of mass moved {:.4g}, beyond max_travel {:.4g}", distance,
                                opt.max_travel));
    }
    if (travel.rotation - rotation_checkpoint >= 2 * M_PI) {
      const double advance = (X * com_M - com_checkpoint).norm();
      if (advance < min_advance_per_turn) {
        return finish(PushStatus::kStuck,
                      fmt::format("turning in place: the centre of mass moved {:.3g} in the last "
                                  "turn, less than {:.3g} (after {} steps)",
                                  advance, min_advance_per_turn, result.steps));
      }
      // A thread drives the part steadily along the push: over all the turns made, the net
      // headway along the force must be at least half the least headway per turn. A part that
      // tumbles about in a cage meets the per-turn test by wandering back and forth (the IKEA
      // chair's seat under a screw torque: 24 turns, 40 000 steps, 0.004 from where it began).
      if (force_norm > 0) {
        const double turns = travel.rotation / (2 * M_PI);
        const double headway = (X * com_M - com_start).dot(force_W) / force_norm;
        if (headway < 0.5 * min_advance_per_turn * std::floor(turns)) {
          return finish(PushStatus::kStuck,
                        fmt::format("no screw headway: {:.3g} along the push after {:.0f} turns, "
                                    "less than half of {:.3g} per turn (after {} steps)",
                                    headway, std::floor(turns), min_advance_per_turn,
                                    result.steps));
        }
      }
      com_checkpoint = X * com_M;
      rotation_checkpoint = travel.rotation;
    }
    if (result.steps % window_steps == 0) {
      const double advance = (X * com_M - com_window_start).norm();
      const double wanted =
          std::max(min_window_advance, options.min_advance_per_turn *
                                           (travel.rotation - window_rotation_start) / (2 * M_PI));
      if (advance < wanted) {
        return finish(PushStatus::kStuck,
                      fmt::format("no headway: the centre of mass moved {:.3g} over the last {} "
                                  "steps, less than {:.3g} (after {} steps)",
                                  advance, window_steps, wanted, result.steps));
      }
      com_window_start = X * com_M;
      window_rotation_start = travel.rotation;
    }
    Isometry3d& slot = history[static_cast<std::size_t>(result.steps % options.stall_steps)];
    if (result.steps >= options.stall_steps &&
        PoseDistance(slot, X, com_M, radius) < kStallFraction * opt.step) {
      return finish(PushStatus::kStuck,
                    fmt::format("no progress over the last {} steps (after {} steps)",
                                options.stall_steps, result.steps));
    }
    slot = X;
  }
}

}  // namespace assemble::physics
