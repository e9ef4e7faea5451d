#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "assemble/geometry/collision.h"
#include "assemble/geometry/mass_properties.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/sdf.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// Length units of an assembly, as the input states them (or `kUnknown`).
enum class Units { kMeter, kCentimeter, kMillimeter, kUnknown };
const char* ToString(Units units);  ///< "m", "cm", "mm", "unknown"
/// Parses "m", "cm", "mm", "unknown" (and long names); nullopt otherwise.
std::optional<Units> ParseUnits(const std::string& text);

/// One part: its mesh in the part frame (cleaned), where it sits in the finished object
/// (`X_WP`, part frame → world) and, if the input gives one, where it rests before assembly.
struct Part {
  std::string id;
  std::filesystem::path mesh_path;  ///< file the mesh came from (for messages and outputs)
  TriangleMesh mesh;
  MeshReport mesh_report;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Isometry3d> X_WP_rest;
};

/// Derived data of one part, built on first use and then shared read-only. Every accessor is
/// thread-safe (std::call_once); the returned references live as long as the Assembly.
class PartGeometry {
 public:
  /// `copy_of`: an earlier part whose mesh this one's may be a moved copy of (the same vertex and
  /// face counts and area). sdf() then checks it (CongruentPose) and, when it is one, moves that
  /// part's field instead of building one. It must outlive this object.
  explicit PartGeometry(const Part& part, const PartGeometry* copy_of = nullptr);
  ~PartGeometry();

  const Part& part() const { return part_; }
  /// The part this one may be a moved copy of (see the constructor), or nullptr.
  const PartGeometry* copy_of() const { return copy_of_; }

  const MassProperties& mass_properties() const;
  const CollisionMesh& collision_mesh() const;
  /// The signed distance field at the default SdfOptions. A moved copy's is its source's, moved
  /// (SignedDistanceField::Moved): one grid serves every copy of a mesh.
  const SignedDistanceField& sdf() const;
  /// The convex hull of the mesh's vertices (Qhull), in the part frame; empty for a flat or
  /// degenerate part. Built once: the sequence, motion and contact levels each need it, and
  /// computing it per caller cost 9 % of the IndustReal gears' plan.
  const TriangleMesh& convex_hull() const;
  /// The hull's vertices, or the mesh's own when the part is flat (no 3-D hull): the extreme
  /// points every support or reach computation needs.
  const std::vector<Eigen::Vector3d>& hull_vertices() const;
  /// 1024 evenly spread surface samples (seed 0), in the part frame.
  const SurfaceSamples& samples() const;
  /// `count` area-uniform surface points for `seed` (SampleSurfaceUniform), in the part frame.
  /// Kept per (count, seed): penetration depths sample the same points at every pose of a path,
  /// and drawing them anew cost a pass over every face each time (a fifth of the nut and bolt's
  /// plan). Thread-safe.
  const std::vector<Eigen::Vector3d>& uniform_samples(std::size_t count, std::uint64_t seed) const;
  /// Warnings produced while building derived data (mass fallback, SDF repair).
  std::vector<std::string> warnings() const;

 private:
  struct Cache;
  const Part& part_;
  const PartGeometry* copy_of_;
  std::unique_ptr<Cache> cache_;
};

/// The target blueprint: parts, poses, units, up. Immutable once built; derived geometry is
/// cached per part and shared read-only across threads. A part whose mesh is a moved (or mirrored)
/// copy of an earlier part's, within a hundredth of that part's default SDF voxel (CongruentPose),
/// shares its signed distance field: the car's four wheels, a generated stack's washers.
class Assembly {
 public:
  Assembly(std::string name, std::vector<Part> parts, Units units, Eigen::Vector3d up);
  Assembly(const Assembly&) = delete;
  Assembly& operator=(const Assembly&) = delete;
  Assembly(Assembly&&) noexcept;
  ~Assembly();

  const std::string& name() const { return name_; }
  Units units() const { return units_; }
  const Eigen::Vector3d& up() const { return up_; }
  std::size_t num_parts() const { return parts_.size(); }
  const std::vector<Part>& parts() const { return parts_; }
  const Part& part(std::size_t index) const { return parts_.at(index); }
  /// Index of the part with this id, or nullopt.
  std::optional<std::size_t> FindPart(const std::string& id) const;
  const PartGeometry& geometry(std::size_t index) const { return *geometry_.at(index); }

  /// World-frame bounds of the assembled blueprint, and their diagonal (the assembly's size, to
  /// which default tolerances are relative).
  Eigen::AlignedBox3d Bounds() const;
  double Diagonal() const { return Bounds().diagonal().norm(); }

 private:
  std::string name_;
  std::vector<Part> parts_;
  Units units_;
  Eigen::Vector3d up_;
  std::vector<std::unique_ptr<PartGeometry>> geometry_;
};

}  // namespace assemble::geometry
