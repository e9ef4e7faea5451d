#include "assemble/geometry/assembly.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <mutex>

#include <tbb/task_arena.h>

#include "assemble/common/error.h"
#include "assemble/common/log.h"
#include "assemble/common/timer.h"
#include "assemble/geometry/congruence.h"
#include "assemble/geometry/convex_hull.h"

namespace assemble::geometry {

const char* ToString(Units units) {
  switch (units) {
    case Units::kMeter: return "m";
    case Units::kCentimeter: return "cm";
    case Units::kMillimeter: return "mm";
    case Units::kUnknown: return "unknown";
  }
  return "unknown";
}

std::optional<Units> ParseUnits(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  if (t == "m" || t == "meter" || t == "meters" || t == "metre" || t == "metres") return Units::kMeter;
  if (t == "cm" || t == "centimeter" || t == "centimeters" || t == "centimetre" ||
      t == "centimetres") {
    return Units::kCentimeter;
  }
  if (t == "mm" || t == "millimeter" || t == "millimeters" || t == "millimetre" ||
      t == "millimetres") {
    return Units::kMillimeter;
  }
  if (t == "unknown") return Units::kUnknown;
  return std::nullopt;
}

namespace {

// Runs a cache build in an isolated TBB region: OpenVDB and our loaders use TBB inside, and
// without isolation a thread waiting in its nested parallel loop could pick up an outer task
// that asks for the same cache, re-entering std::call_once on the same flag (a deadlock).
template <typename F>
void Isolated(F&& build) {
  tbb::this_task_arena::isolate(std::forward<F>(build));
}

}  // namespace

struct PartGeometry::Cache {
  std::once_flag mass_once, collision_once, sdf_once, samples_once, hull_once;
  TriangleMesh hull;
  MassProperties mass;
  std::unique_ptr<CollisionMesh> collision;
  std::shared_ptr<const SignedDistanceField> sdf;
  std::vector<std::string> sdf_warnings;  // the build's, which copies repeat
  SurfaceSamples samples;
  std::mutex uniform_mutex;
  // Node-based: references handed out stay valid while others are added.
  std::map<std::pair<std::size_t, std::uint64_t>, std::vector<Eigen::Vector3d>> uniform;
  mutable std::mutex warnings_mutex;
  std::vector<std::string> warnings;
  void AddWarnings(const std::vector<std::string>& more) {
    std::lock_guard lock(warnings_mutex);
    warnings.insert(warnings.end(), more.begin(), more.end());
  }
};

PartGeometry::PartGeometry(const Part& part, const PartGeometry* copy_of)
    : part_(part), copy_of_(copy_of), cache_(std::make_unique<Cache>()) {}
PartGeometry::~PartGeometry() = default;

const MassProperties& PartGeometry::mass_properties() const {
  std::call_once(cache_->mass_once, [this] {
    Isolated([this] {
      std::vector<std::string> warnings;
      cache_->mass = ComputeMassProperties(part_.mesh, part_.mesh_report.topology, &warnings);
      cache_->AddWarnings(warnings);
    });
  });
  return cache_->mass;
}

const CollisionMesh& PartGeometry::collision_mesh() const {
  std::call_once(cache_->collision_once,
                 [this] { cache_->collision = std::make_unique<CollisionMesh>(part_.mesh); });
  return *cache_->collision;
}

const SignedDistanceField& PartGeometry::sdf() const {
  std::call_once(cache_->sdf_once, [this] {
    if (copy_of_ != nullptr) {
      // Within a hundredth of the source's voxel, far below what its lookups resolve.
      const TriangleMesh& source = copy_of_->part().mesh;
      const double tolerance = 1e-2 * source.Diagonal() / SdfOptions{}.resolution;
      if (const auto X_PS = CongruentPose(copy_of_->collision_mesh(), part_.mesh, tolerance)) {
        // The source's own call_once (built by whichever thread asks first); the grid outlives
        // it in the moved field.
        copy_of_->sdf();
        cache_->sdf = SignedDistanceField::Moved(copy_of_->cache_->sdf, *X_PS);
        cache_->sdf_warnings = copy_of_->cache_->sdf_warnings;
        cache_->AddWarnings(cache_->sdf_warnings);
        log::Debug("part {} is a moved copy of part {}: it shares its signed distance field",
                   part_.id, copy_of_->part().id);
        return;
      }
      log::Debug("part {} has part {}'s vertex and face counts and area but is not a moved copy "
                 "of it: it builds its own signed distance field",
                 part_.id, copy_of_->part().id);
    }
    Isolated([this] {
      const Stopwatch clock;
      cache_->sdf = SignedDistanceField::Build(part_.mesh, SdfOptions{}, &cache_->sdf_warnings);
      cache_->AddWarnings(cache_->sdf_warnings);
      log::Debug("part {}: signed distance field of {} triangles (voxelised from {}), {} active "
                 "voxels, in {:.0f} ms",
                 part_.id, part_.mesh.faces.size(), cache_->sdf->voxelised_triangles(),
                 cache_->sdf->active_voxels(), clock.ElapsedMs());
    });
  });
  return *cache_->sdf;
}

const TriangleMesh& PartGeometry::convex_hull() const {
  std::call_once(cache_->hull_once, [this] { cache_->hull = ConvexHull(part_.mesh.vertices); });
  return cache_->hull;
}

const std::vector<Eigen::Vector3d>& PartGeometry::hull_vertices() const {
  const TriangleMesh& hull = convex_hull();
  return hull.empty() ? part_.mesh.vertices : hull.vertices;
}

const SurfaceSamples& PartGeometry::samples() const {
  std::call_once(cache_->samples_once,
                 [this] { cache_->samples = SampleSurfaceEven(part_.mesh, 1024, /*seed=*/0); });
  return cache_->samples;
}

const std::vector<Eigen::Vector3d>& PartGeometry::uniform_samples(std::size_t count,
                                                                std::uint64_t seed) const {
  const auto key = std::make_pair(count, seed);
  {
    const std::lock_guard lock(cache_->uniform_mutex);
    if (auto it = cache_->uniform.find(key); it != cache_->uniform.end()) return it->second;
  }
  // Drawn outside the lock; when two threads draw the same set, the first stored wins (they are
  // identical: the sampler is deterministic for a seed).
  std::vector<Eigen::Vector3d> points = SampleSurfaceUniform(part_.mesh, count, seed).points;
  const std::lock_guard lock(cache_->uniform_mutex);
  return cache_->uniform.emplace(key, std::move(points)).first->second;
}

std::vector<std::string> PartGeometry::warnings() const {
  std::lock_guard lock(cache_->warnings_mutex);
  return cache_->warnings;
}

Assembly::Assembly(std::string name, std::vector<Part> parts, Units units, Eigen::Vector3d up)
    : name_(std::move(name)), parts_(std::move(parts)), units_(units), up_(std::move(up)) {
  ASSEMBLE_THROW_UNLESS(up_.norm() > 0, "Assembly: the up vector must be non-zero");
  up_.normalize();
  geometry_.reserve(parts_.size());
  // A part that may be a moved copy of an earlier one (the first with its vertex and face counts
  // and area) names it; its sdf() confirms the copy (CongruentPose) before sharing that field.
  std::vector<double> areas;
  for (const Part& part : parts_) {
    areas.push_back(part.mesh.SurfaceArea());
    const PartGeometry* copy_of = nullptr;
    for (std::size_t s = 0; s + 1 < areas.size() && copy_of == nullptr; ++s) {
      const TriangleMesh& source = parts_[s].mesh;
      if (geometry_[s]->copy_of() == nullptr && !part.mesh.empty() &&
          source.vertices.size() == part.mesh.vertices.size() &&
          source.faces.size() == part.mesh.faces.size() &&
          std::abs(areas[s] - areas.back()) <= 1e-6 * areas[s]) {
        copy_of = geometry_[s].get();
      }
    }
    geometry_.push_back(std::make_unique<PartGeometry>(part, copy_of));
  }
}

Assembly::Assembly(Assembly&&) noexcept = default;
Assembly::~Assembly() = default;

std::optional<std::size_t> Assembly::FindPart(const std::string& id) const {
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    if (parts_[i].id == id) return i;
  }
  return std::nullopt;
}

Eigen::AlignedBox3d Assembly::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Part& part : parts_) {
    for (const Eigen::Vector3d& v : part.mesh.vertices) box.extend(part.X_WP * v);
  }
  return box;
}

}  // namespace assemble::geometry
