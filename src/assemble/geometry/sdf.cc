#include "assemble/geometry/sdf.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <vector>

#include <meshoptimizer.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>

#include "assemble/common/error.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/winding_number.h"

namespace assemble::geometry {

using Leaf = openvdb::FloatGrid::TreeType::LeafNodeType;

// The grid, and a dense table of its 8³ blocks over the box of its leaves: each block's leaf, or
// the value and state of the tile or background that fills it (a block without a leaf lies in
// one tile, since tiles are whole child slots of the internal nodes). A lookup then finds its
// block by index instead of walking the tree through the accessor: the accessor's walks, for
// the third of the cells whose corners straddle leaves, were 11 % of a labelling's time. The
// values read are the grid's own, so every lookup returns the same as through the accessor.
// Hand-written: OpenVDB's trees and accessors have no such flat index.
struct SignedDistanceField::Grid {
  openvdb::FloatGrid::Ptr grid;
  struct Block {
    const Leaf* leaf = nullptr;
    float value = 0;
    bool active = false;
  };
  openvdb::Coord origin;  // lowest block, in blocks (leaf origin / 8)
  openvdb::Coord dims{0, 0, 0};
  std::vector<Block> blocks;  // x-major; empty: no table (too large)
  static constexpr double kMaxBlocks = 1 << 20;  // 16 MB of table

  void BuildBlockTable() {
    constexpr openvdb::Int32 kDim = static_cast<openvdb::Int32>(Leaf::DIM);
    blocks.clear();
    dims = openvdb::Coord(0, 0, 0);
    const openvdb::FloatGrid::TreeType& tree = grid->tree();
    if (tree.leafCount() == 0) return;
    openvdb::Coord lo = openvdb::Coord::max(), hi = openvdb::Coord::min();
    for (auto it = tree.cbeginLeaf(); it; ++it) {
      const openvdb::Coord b = BlockOf(it->origin());
      lo.minComponent(b);
      hi.maxComponent(b);
    }
    const openvdb::Coord span = hi - lo + openvdb::Coord(1, 1, 1);
    // At the default 256 voxels a diagonal a part has at most 33³ blocks; a far finer voxel
    // (SdfOptions::voxel_size) could make the dense table larger than the sparse grid, and then
    // it is not built and every lookup goes through the accessor.
    if (static_cast<double>(span.x()) * span.y() * span.z() > kMaxBlocks) return;
    origin = lo;
    dims = span;
    blocks.assign(static_cast<std::size_t>(dims.x()) * dims.y() * dims.z(), Block{});
    const openvdb::FloatGrid::ConstAccessor accessor = grid->getConstAccessor();
    for (int x = 0; x < dims.x(); ++x) {
      for (int y = 0; y < dims.y(); ++y) {
        for (int z = 0; z < dims.z(); ++z) {
          const openvdb::Coord b = origin + openvdb::Coord(x, y, z);
          const openvdb::Coord first(b.x() * kDim, b.y() * kDim, b.z() * kDim);
          Block& block = blocks[Index(x, y, z)];
          block.leaf = tree.probeConstLeaf(first);
          if (block.leaf == nullptr) block.active = accessor.probeValue(first, block.value);
        }
      }
    }
  }
  static openvdb::Coord BlockOf(const openvdb::Coord& xyz) {
    return openvdb::Coord(xyz.x() >> Leaf::LOG2DIM, xyz.y() >> Leaf::LOG2DIM,
                          xyz.z() >> Leaf::LOG2DIM);
  }
  std::size_t Index(int x, int y, int z) const {
    return (static_cast<std::size_t>(x) * dims.y() + y) * dims.z() + z;
  }
  // The block holding voxel xyz, or null outside the table.
  const Block* Find(const openvdb::Coord& xyz) const {
    const openvdb::Coord b = BlockOf(xyz) - origin;
    if (b.x() < 0 || b.y() < 0 || b.z() < 0 || b.x() >= dims.x() || b.y() >= dims.y() ||
        b.z() >= dims.z()) {
      return nullptr;
    }
    return &blocks[Index(b.x(), b.y(), b.z())];
  }
};

struct SignedDistanceField::Query::Accessor {
  explicit Accessor(const openvdb::FloatGrid& grid) : accessor(grid.getConstAccessor()) {}
  openvdb::FloatGrid::ConstAccessor accessor;
};

namespace {

void InitializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// The mesh as OpenVDB's voxeliser takes it, simplified with at most `max_error` (mesh units) when
// that is positive. Simplification is meshoptimizer's (quadric edge collapse); borders of an open
// mesh are locked so its holes, which the sign test and FillHoles look at, stay as they are.
struct VoxelInput {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
};

VoxelInput MakeVoxelInput(const TriangleMesh& mesh, double max_error) {
  VoxelInput input;
  input.points.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    input.points.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()),
                              static_cast<float>(v.z()));
  }
  std::vector<unsigned int> indices;
  indices.reserve(3 * mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<unsigned int>(f[k]));
  }
  if (max_error > 0 && !indices.empty()) {
    static_assert(sizeof(openvdb::Vec3s) == 3 * sizeof(float));
    const float* positions = &input.points[0][0];
    const float scale =
        meshopt_simplifyScale(positions, input.points.size(), sizeof(openvdb::Vec3s));
    if (scale > 0) {
      std::vector<unsigned int> kept(indices.size());
      const std::size_t count = meshopt_simplify(
          kept.data(), indices.data(), indices.size(), positions, input.points.size(),
          sizeof(openvdb::Vec3s), /*target_index_count=*/0, static_cast<float>(max_error / scale),
          meshopt_SimplifyLockBorder, /*result_error=*/nullptr);
      if (count > 0) {
        kept.resize(count);
        indices = std::move(kept);
      }
    }
  }
  input.triangles.reserve(indices.size() / 3);
  for (std::size_t k = 0; k + 2 < indices.size(); k += 3) {
    input.triangles.emplace_back(indices[k], indices[k + 1], indices[k + 2]);
  }
  return input;
}

openvdb::FloatGrid::Ptr MeshToSdf(const VoxelInput& input, double voxel, float exterior_voxels,
                                  float interior_voxels) {
  InitializeOpenVdb();
  const std::vector<openvdb::Vec4I> quads;
  const openvdb::math::Transform::Ptr transform =
      openvdb::math::Transform::createLinearTransform(voxel);
  return openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
      *transform, input.points, input.triangles, quads, exterior_voxels, interior_voxels);
}

// Fraction of test points where the field's sign disagrees with the generalised winding number,
// among points where both are confident.
double SignMismatchFraction(const TriangleMesh& mesh, const SignedDistanceField& field) {
  const SurfaceSamples samples = SampleSurfaceUniform(mesh, 32, /*seed=*/7);
  const double offset = 2.0 * field.voxel_size();
  const SignedDistanceField::Query query(field);
  int tested = 0, wrong = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (const double side : {-1.0, 1.0}) {
      const Eigen::Vector3d p = samples.points[i] + side * offset * samples.normals[i];
      const double w = WindingNumber(mesh, p);
      const double phi = query.Distance(p);
      if (std::abs(w - 0.5) < 0.3 || std::abs(phi) < field.voxel_size()) continue;
      ++tested;
      if ((w > 0.5) != (phi < 0)) ++wrong;
    }
  }
  return tested == 0 ? 0.0 : static_cast<double>(wrong) / tested;
}

}  // namespace

double TrianglesPerVoxel2(const TriangleMesh& mesh, double voxel) {
  return static_cast<double>(mesh.faces.size()) * voxel * voxel /
         std::max(mesh.SurfaceArea(), 1e-300);
}

SignedDistanceField::~SignedDistanceField() = default;

std::shared_ptr<const SignedDistanceField> SignedDistanceField::Build(
    const TriangleMesh& mesh, const SdfOptions& options, std::vector<std::string>* warnings) {
  ASSEMBLE_THROW_UNLESS(!mesh.empty() && mesh.Diagonal() > 0,
                        "SignedDistanceField::Build: the mesh is empty");
  ASSEMBLE_THROW_UNLESS(options.voxel_size >= 0 && options.resolution > 0 &&
                            options.exterior_band_voxels >= 1 &&
                            options.simplify_error_voxels >= 0,
                        "SignedDistanceField::Build: bad options (voxel {}, resolution {}, "
                        "band {}, simplification error {})",
                        options.voxel_size, options.resolution, options.exterior_band_voxels,
                        options.simplify_error_voxels);
  const double diagonal = mesh.Diagonal();
  const double voxel = options.voxel_size > 0 ? options.voxel_size : diagonal / options.resolution;
  const double interior_voxels =
      std::max(2.0, options.interior_band_relative * diagonal / voxel);

  std::shared_ptr<SignedDistanceField> field(new SignedDistanceField());
  field->voxel_size_ = voxel;
  field->exterior_band_ = options.exterior_band_voxels * voxel;
  field->interior_band_ = interior_voxels * voxel;
  auto grid = std::make_shared<Grid>();
  field->grid_ = grid;
  const auto exterior = static_cast<float>(options.exterior_band_voxels);
  const auto interior = static_cast<float>(interior_voxels);
  const bool fine = TrianglesPerVoxel2(mesh, voxel) >= options.simplify_min_triangles_per_voxel2;
  const double max_error = fine ? options.simplify_error_voxels * voxel : 0.0;
  VoxelInput input = MakeVoxelInput(mesh, max_error);
  grid->grid = MeshToSdf(input, voxel, exterior, interior);
  field->voxelised_triangles_ = input.triangles.size();
  // The sign is always tested against the mesh as given. Should the simplified mesh have failed
  // it where the full one would not, the full one is voxelised before any holes are filled.
  double mismatch = SignMismatchFraction(mesh, *field);
  if (mismatch > 0.1 && input.triangles.size() < mesh.faces.size()) {
    input = MakeVoxelInput(mesh, 0);
    grid->grid = MeshToSdf(input, voxel, exterior, interior);
    field->voxelised_triangles_ = input.triangles.size();
    mismatch = SignMismatchFraction(mesh, *field);
  }
  if (mismatch > 0.1) {
    std::size_t loops = 0;
    const TriangleMesh repaired = FillHoles(mesh, &loops);
    auto keep = std::move(grid->grid);
    const VoxelInput repaired_input = MakeVoxelInput(repaired, max_error);
    grid->grid = MeshToSdf(repaired_input, voxel, exterior, interior);
    const std::size_t kept_triangles = field->voxelised_triangles_;
    field->voxelised_triangles_ = repaired_input.triangles.size();
    if (loops > 0 && SignMismatchFraction(mesh, *field) <= 0.1) {
      field->repaired_ = true;
      if (warnings) {
        warnings->push_back(fmt::format(
            "signed distance field: the mesh's holes let the inside read as outside; filled {} "
            "boundary loops to restore the sign",
            loops));
      }
    } else {
      grid->grid = std::move(keep);
      field->voxelised_triangles_ = kept_triangles;
      field->sign_reliable_ = false;
      if (warnings) {
        warnings->push_back(
            "signed distance field: the sign is unreliable (the mesh has holes that could not be "
            "filled); inside points may read as outside");
      }
    }
  }
  grid->BuildBlockTable();
  return field;
}

std::shared_ptr<const SignedDistanceField> SignedDistanceField::Moved(
    std::shared_ptr<const SignedDistanceField> field, const Eigen::Isometry3d& X_CF) {
  ASSEMBLE_THROW_UNLESS(field != nullptr && X_CF.matrix().allFinite(),
                        "SignedDistanceField::Moved: no field or a non-finite pose");
  std::shared_ptr<SignedDistanceField> moved(new SignedDistanceField(*field));
  moved->X_GF_ = field->X_GF_ * X_CF.inverse();
  moved->moved_ = true;
  return moved;
}

std::size_t SignedDistanceField::active_voxels() const {
  return static_cast<std::size_t>(grid_->grid->activeVoxelCount());
}

std::size_t SignedDistanceField::memory_bytes() const {
  return static_cast<std::size_t>(grid_->grid->memUsage());
}

SignedDistanceField::Query::Query(const SignedDistanceField& field)
    : field_(&field), accessor_(std::make_unique<Accessor>(*field.grid_->grid)) {}
SignedDistanceField::Query::~Query() = default;
SignedDistanceField::Query::Query(Query&&) noexcept = default;

SdfSample SignedDistanceField::Query::Evaluate(const Eigen::Vector3d& p) const {
  if (!field_->moved_) return EvaluateInGrid(p);
  SdfSample sample = EvaluateInGrid(field_->X_GF_ * p);
  sample.gradient = field_->X_GF_.linear().transpose() * sample.gradient;
  return sample;
}

SdfSample SignedDistanceField::Query::EvaluateInGrid(const Eigen::Vector3d& p) const {
  // Trilinear interpolation of the 8 voxel values around p and the interpolant's exact gradient:
  // as fast as OpenVDB's BoxSampler for the value alone (measured in ../shared/DEPENDENCIES.md).
  const double h = field_->voxel_size_;
  const Eigen::Vector3d x = p / h;  // index space: voxel centres at integers
  const Eigen::Vector3d base = x.array().floor();
  const Eigen::Vector3d t = x - base;
  const openvdb::Coord c(static_cast<openvdb::Int32>(base.x()), static_cast<openvdb::Int32>(base.y()),
                         static_cast<openvdb::Int32>(base.z()));
  double d[2][2][2];
  bool all_active = true;
  // A cell whose corners are all in one 8³ leaf (7 positions in 8 along each axis: 343 of 512)
  // reads them from it by offset; the rest read corner by corner. Either finds its leaves (or
  // tiles) in the block table (Grid); only a field without a table, and corners beyond every
  // leaf, go through the accessor.
  constexpr openvdb::Int32 kLast = static_cast<openvdb::Int32>(Leaf::DIM) - 1;
  const bool one_leaf =
      (c.x() & kLast) != kLast && (c.y() & kLast) != kLast && (c.z() & kLast) != kLast;
  const Grid& grid = *field_->grid_;
  const Leaf* leaf = nullptr;
  if (one_leaf && grid.blocks.empty()) {
    leaf = accessor_->accessor.probeConstLeaf(c);
  } else if (one_leaf) {
    const Grid::Block* block = grid.Find(c);
    leaf = block != nullptr ? block->leaf : nullptr;
  }
  if (leaf != nullptr) {
    const openvdb::Index base_offset = Leaf::coordToOffset(c);
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        for (int k = 0; k < 2; ++k) {
          const openvdb::Index offset =
              base_offset + (i << (2 * Leaf::LOG2DIM)) + (j << Leaf::LOG2DIM) + k;
          all_active &= leaf->isValueOn(offset);
          d[i][j][k] = leaf->getValue(offset);
        }
      }
    }
  } else {
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        for (int k = 0; k < 2; ++k) {
          const openvdb::Coord corner = c.offsetBy(i, j, k);
          const Grid::Block* b = grid.Find(corner);
          float value;
          if (b == nullptr) {  // beyond every leaf: a tile or the background
            all_active &= accessor_->accessor.probeValue(corner, value);
          } else if (b->leaf != nullptr) {
            const openvdb::Index offset = Leaf::coordToOffset(corner);
            all_active &= b->leaf->isValueOn(offset);
            value = b->leaf->getValue(offset);
          } else {
            all_active &= b->active;
            value = b->value;
          }
          d[i][j][k] = value;
        }
      }
    }
  }
  const double u = t.x(), v = t.y(), w = t.z();
  auto lerp = [](double a, double b, double s) { return a + s * (b - a); };
  // Interpolate along z, then y, then x; keep the partial results for the gradient.
  double e[2][2];
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) e[i][j] = lerp(d[i][j][0], d[i][j][1], w);
  }
  const double f0 = lerp(e[0][0], e[0][1], v), f1 = lerp(e[1][0], e[1][1], v);
  SdfSample sample;
  sample.distance = lerp(f0, f1, u);
  const double dx = f1 - f0;
  const double dy = lerp(e[0][1] - e[0][0], e[1][1] - e[1][0], u);
  double dz_edges[2][2];
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) dz_edges[i][j] = d[i][j][1] - d[i][j][0];
  }
  const double dz =
      lerp(lerp(dz_edges[0][0], dz_edges[0][1], v), lerp(dz_edges[1][0], dz_edges[1][1], v), u);
  sample.gradient = Eigen::Vector3d(dx, dy, dz) / h;
  sample.in_band = all_active;
  return sample;
}

VolumeMoments VoxelVolumeMoments(const SignedDistanceField& field) {
  VolumeMoments moments;
  const openvdb::FloatGrid::Ptr& grid = field.grid_->grid;
  const double voxel_size = field.voxel_size();
  // Every value below zero, active voxel or inactive tile, is inside; each is an axis-aligned box
  // whose moments are exact: V, V c, V (c cᵀ + diag(d²)/12).
  for (auto it = grid->cbeginValueAll(); it; ++it) {
    if (!(*it < 0)) continue;
    openvdb::CoordBBox box;
    it.getBoundingBox(box);
    const openvdb::Coord lo = box.min(), hi = box.max();
    const Eigen::Vector3d size = voxel_size * Eigen::Vector3d(hi.x() - lo.x() + 1.0,
                                                              hi.y() - lo.y() + 1.0,
                                                              hi.z() - lo.z() + 1.0);
    const Eigen::Vector3d centre = 0.5 * voxel_size * Eigen::Vector3d(lo.x() + hi.x(), lo.y() + hi.y(),
                                                                      lo.z() + hi.z());
    const double volume = size.prod();
    moments.volume += volume;
    moments.first += volume * centre;
    moments.second += volume * (centre * centre.transpose()) +
                      (volume / 12.0) * size.cwiseProduct(size).asDiagonal().toDenseMatrix();
  }
  if (!field.moved_) return moments;
  // Into the field's frame: x = R x_G + t with (R, t) = X_GF⁻¹.
  const Eigen::Isometry3d X_FG = field.X_GF_.inverse();
  const Eigen::Matrix3d R = X_FG.linear();
  const Eigen::Vector3d t = X_FG.translation();
  const Eigen::Vector3d first = R * moments.first;
  VolumeMoments result;
  result.volume = moments.volume;
  result.first = first + moments.volume * t;
  result.second = R * moments.second * R.transpose() + first * t.transpose() +
                  t * first.transpose() + moments.volume * (t * t.transpose());
  return result;
}

}  // namespace assemble::geometry
