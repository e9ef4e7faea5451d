#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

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
  /// Before voxelising, a finely tessellated mesh is simplified (meshoptimizer's edge collapses
  /// under a quadric error bound, topology and open borders kept) with at most this error, in
  /// voxels; 0 keeps every triangle. OpenVDB's build time grows with the triangle count, and CAD
  /// exports are often tessellated far finer than a voxel: at 0.02 voxel the 24k-triangle 8 mm
  /// peg voxelises from 702 triangles, 2.6 to 3.3x faster (two bench_sdf runs), and its field
  /// moves by at most 0.07 voxel within half a voxel of the surface (the fields' own largest |φ|
  /// on the surface is 0.2 to 2 voxel on the real parts: trilinear interpolation rounds edges).
  double simplify_error_voxels = 0.02;
  /// Only meshes with at least this many triangles per voxel² of surface are simplified. Coarser
  /// meshes gain nothing measurable (their build time is in the band's voxels), and the quadric
  /// bound is not a distance bound: on two IKEA panels of 0.03 to 0.05 triangles per voxel², the
  /// simplified fields moved by 0.65 and 0.8 voxel at a feature. Above 0.1 the real parts moved by
  /// at most 0.29 voxel (the Factory bolt's thread), 0.18 (the nut, the Fabrica car's body) and
  /// at most 0.12 on the other 18.
  double simplify_min_triangles_per_voxel2 = 0.1;
};

/// Triangles per voxel² of surface: how finely `mesh` is tessellated against voxels of edge
/// `voxel` (what SdfOptions::simplify_min_triangles_per_voxel2 is compared with).
double TrianglesPerVoxel2(const TriangleMesh& mesh, double voxel);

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
  /// Builds the field (from the mesh simplified as `options` says). If the sign test against the
  /// generalised winding number fails (a mesh with a real hole reads inside as outside), fills
  /// the mesh's holes and builds again; if that also fails the field is kept with
  /// `sign_reliable() == false` and a warning. Warnings are appended to `warnings`. Throws
  /// PreconditionError for an empty mesh.
  static std::shared_ptr<const SignedDistanceField> Build(const TriangleMesh& mesh,
                                                          const SdfOptions& options,
                                                          std::vector<std::string>* warnings);
  /// The field of a moved copy of `field`'s mesh, sharing its grid (nothing is built): `X_CF`
  /// carries the field's frame F onto the copy's frame C (a copy vertex is `X_CF` times the
  /// original's; a rotation or a reflection). Lookups map their point into F and the gradient
  /// back into C. Distances do not change under an isometry, so this is the copy's field, on the
  /// original's voxel lattice (a rotated copy's own build would pick other voxels and, from its
  /// rotated bounding box, another voxel size). Bands, flags and memory are the original's.
  static std::shared_ptr<const SignedDistanceField> Moved(
      std::shared_ptr<const SignedDistanceField> field, const Eigen::Isometry3d& X_CF);
  ~SignedDistanceField();

  double voxel_size() const { return voxel_size_; }
  double exterior_band() const { return exterior_band_; }
  double interior_band() const { return interior_band_; }
  bool sign_reliable() const { return sign_reliable_; }
  bool repaired() const { return repaired_; }
  std::size_t active_voxels() const;
  /// Triangles the field was voxelised from (fewer than the mesh's after simplification).
  std::size_t voxelised_triangles() const { return voxelised_triangles_; }
  std::size_t memory_bytes() const;  ///< of the grid, which moved copies share
  /// True for a field made by Moved (it shares another's grid).
  bool moved() const { return moved_; }

  /// Thread-local lookups. Points in the mesh's frame.
  class Query {
   public:
    explicit Query(const SignedDistanceField& field);
    ~Query();
    Query(Query&&) noexcept;
    SdfSample Evaluate(const Eigen::Vector3d& p) const;
    double Distance(const Eigen::Vector3d& p) const { return Evaluate(p).distance; }

   private:
    SdfSample EvaluateInGrid(const Eigen::Vector3d& p_G) const;  // p in the grid's frame
    struct Accessor;
    const SignedDistanceField* field_;
    std::unique_ptr<Accessor> accessor_;
  };

  struct Grid;  // OpenVDB grid, kept out of this header

 private:
  SignedDistanceField() = default;
  SignedDistanceField(const SignedDistanceField&) = default;  // for Moved: shares the grid
  std::shared_ptr<const Grid> grid_;
  /// Maps this field's frame to the grid's (identity unless moved_).
  Eigen::Isometry3d X_GF_ = Eigen::Isometry3d::Identity();
  bool moved_ = false;
  double voxel_size_ = 0;
  double exterior_band_ = 0;
  double interior_band_ = 0;
  bool sign_reliable_ = true;
  bool repaired_ = false;
  std::size_t voxelised_triangles_ = 0;

  friend VolumeMoments VoxelVolumeMoments(const SignedDistanceField& field);
};

/// Volume moments of the solid a field encloses, integrated over its interior voxels and tiles
/// (the voxelisation fallback for open meshes). Zero volume when it has no interior.
VolumeMoments VoxelVolumeMoments(const SignedDistanceField& field);

}  // namespace assemble::geometry
