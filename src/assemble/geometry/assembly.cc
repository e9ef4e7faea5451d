#include "assemble/geometry/assembly.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <mutex>

#include <tbb/task_arena.h>

#include "assemble/common/error.h"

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
  std::once_flag mass_once, collision_once, sdf_once, samples_once;
  MassProperties mass;
  std::unique_ptr<CollisionMesh> collision;
  std::shared_ptr<const SignedDistanceField> sdf;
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

PartGeometry::PartGeometry(const Part& part) : part_(part), cache_(std::make_unique<Cache>()) {}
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
    Isolated([this] {
      std::vector<std::string> warnings;
      cache_->sdf = SignedDistanceField::Build(part_.mesh, SdfOptions{}, &warnings);
      cache_->AddWarnings(warnings);
    });
  });
  return *cache_->sdf;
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
  for (const Part& part : parts_) geometry_.push_back(std::make_unique<PartGeometry>(part));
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
