#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::geometry {

/// Edge and shell structure of a triangle mesh.
struct MeshTopology {
  std::size_t open_edges = 0;          ///< edges used by exactly one face (holes, cracks)
  std::size_t nonmanifold_edges = 0;   ///< edges used by three or more faces
  std::size_t inconsistent_edges = 0;  ///< edges whose two faces traverse them the same way
  std::size_t shells = 0;              ///< connected components (through shared vertices)

  /// Closed 2-manifold with consistent orientation.
  bool watertight() const {
    return open_edges == 0 && nonmanifold_edges == 0 && inconsistent_edges == 0;
  }
};

/// Computes the topology of `mesh` as it is (no welding).
MeshTopology AnalyzeTopology(const TriangleMesh& mesh);

struct CleanOptions {
  /// Vertices closer than this fraction of the mesh's bounding-box diagonal are merged.
  double weld_tolerance_relative = 1e-7;
};

/// What CleanMesh found and changed.
struct MeshReport {
  std::size_t input_vertices = 0;
  std::size_t input_faces = 0;
  std::size_t welded_vertices = 0;        ///< vertices merged into another
  std::size_t degenerate_faces = 0;       ///< removed: repeated vertex or zero area
  std::size_t duplicate_faces = 0;        ///< removed: same three vertices as an earlier face
  std::size_t unreferenced_vertices = 0;  ///< removed: used by no face
  bool flipped_inside_out = false;        ///< closed mesh with negative volume, all faces flipped
  MeshTopology topology;                  ///< after cleaning

  /// One human-readable line per problem worth a warning (empty when the mesh is clean).
  std::vector<std::string> Warnings() const;
};

/// Welds duplicate vertices, drops degenerate and duplicate faces and unreferenced vertices, and
/// flips an inside-out closed mesh. Never throws on bad geometry; an empty result is possible
/// (every face degenerate) and is the caller's to refuse.
TriangleMesh CleanMesh(const TriangleMesh& mesh, const CleanOptions& options, MeshReport* report);

/// Signed volume by the divergence theorem (positive for an outward-oriented closed mesh).
double SignedVolume(const TriangleMesh& mesh);

}  // namespace assemble::geometry

namespace assemble::geometry {

/// Closes every boundary loop of `mesh` with a fan of triangles around the loop's centroid,
/// oriented to match the neighbouring faces. Meant for real holes (missing faces); cracks between
/// T-junctions close too but need no repair. `loops_filled` (optional) receives the count.
TriangleMesh FillHoles(const TriangleMesh& mesh, std::size_t* loops_filled = nullptr);

}  // namespace assemble::geometry
