#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "assemble/geometry/mass_properties.h"
#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

struct SdfOptions {
  /// Voxel edge length in mesh units; 0 means `diagonal / resolution`.
  double voxel_size = 0;
  /// Voxels across the mesh's bounding-box diagonal when voxel_size is 0. Lookups are accurate
  /// to a small fraction of a voxel near the surface (trilinear on exact distances), so tight fits
  /// need no finer grid; the build time grows with the square of this.
  double resolution = 256;
  /// Narrow band outside the surface, in voxels: distances beyond it read as the band's edge.
  /// Two voxels are what OpenVDB's voxelisation computes exactly in one pass; a wider band (either
  /// side) adds its narrow-band expansion, about 1.6x the build time at 3 voxels.
  double exterior_band_voxels = 2;
  /// Band inside the surface, as a fraction of the diagonal (at least 2 voxels): the deepest
  /// penetration the field measures exactly; deeper points read as the band's edge (still < 0).
  double interior_band_relative = 0;
};

/// Result of a signed-distance lookup: distance (positive outside, negative inside) and its
/// gradient (the trilinear interpolant's exact gradient; ~unit length near the surface).
struct SdfSample {
  double distance = 0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  bool in_band = false;  ///< false where the value is clamped at a band edge
};

/// A narrow-band signed distance field of one mesh (OpenVDB level set), in the mesh's frame and
/// units. Immutable after Build and safe to share between threads; each thread makes its own
/// Query (it holds an OpenVDB accessor cache).
class SignedDistanceField {
 public:
  /// Builds the field. If the sign test against the generalised winding number fails (a mesh with
  /// a real hole reads inside as outside), fills the mesh's holes and builds again; if that also
  /// fails the field is kept with `sign_reliable() == false` and a warning. Warnings are appended
  /// to `warnings`. Throws PreconditionError for an empty mesh.
  static std::shared_ptr<const SignedDistanceField> Build(const TriangleMesh& mesh,
                                                          const SdfOptions& options,
                                                          std::vector<std::string>* warnings);
  ~SignedDistanceField();

  double voxel_size() const { return voxel_size_; }
  double exterior_band() const { return exterior_band_; }
  double interior_band() const { return interior_band_; }
  bool sign_reliable() const { return sign_reliable_; }
  bool repaired() const { return repaired_; }
  std::size_t active_voxels() const;
  std::size_t memory_bytes() const;

  /// Thread-local lookups. Points in the mesh's frame.
  class Query {
   public:
    explicit Query(const SignedDistanceField& field);
    ~Query();
    Query(Query&&) noexcept;
    SdfSample Evaluate(const Eigen::Vector3d& p) const;
    double Distance(const Eigen::Vector3d& p) const { return Evaluate(p).distance; }

   private:
    struct Accessor;
    const SignedDistanceField* field_;
    std::unique_ptr<Accessor> accessor_;
  };

  struct Grid;  // OpenVDB grid, kept out of this header

 private:
  SignedDistanceField() = default;
  std::unique_ptr<Grid> grid_;
  double voxel_size_ = 0;
  double exterior_band_ = 0;
  double interior_band_ = 0;
  bool sign_reliable_ = true;
  bool repaired_ = false;

  friend VolumeMoments VoxelVolumeMoments(const SignedDistanceField& field);
};

/// Volume moments of the solid a field encloses, integrated over its interior voxels and tiles
/// (the voxelisation fallback for open meshes). Zero volume when it has no interior.
VolumeMoments VoxelVolumeMoments(const SignedDistanceField& field);

}  // namespace assemble::geometry
