#include "assemble/geometry/sdf.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/common/rng.h"
#include "assemble/geometry/primitives.h"

namespace assemble::geometry {
namespace {

// Exact signed distance to an origin-centred box with half extents h.
double BoxSdf(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

TEST(SdfTest, BoxSignAndMagnitudeWithinTheBands) {
  const Eigen::Vector3d size(2, 1, 0.5);
  const TriangleMesh box = MakeBox(size);
  SdfOptions options;
  options.voxel_size = 0.01;
  options.interior_band_relative = 0.1;  // 0.23: the whole interior of the 0.5 slab
  const auto field = SignedDistanceField::Build(box, options, nullptr);
  EXPECT_TRUE(field->sign_reliable());
  EXPECT_FALSE(field->repaired());
  EXPECT_NEAR(field->exterior_band(), options.exterior_band_voxels * 0.01, 1e-12);
  const SignedDistanceField::Query query(*field);
  Rng rng(3);
  int checked = 0, checked_outside = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-1.1, 1.1), rng.Uniform(-0.6, 0.6), rng.Uniform(-0.3, 0.3));
    const double exact = BoxSdf(p, size / 2);
    const SdfSample s = query.Evaluate(p);
    // A lookup reads the 8 voxel centres around p, up to 0.87 voxels away: exact within the bands
    // less one voxel; beyond, the value is clamped but keeps its sign.
    if (exact > field->exterior_band() - 0.01 || exact < -field->interior_band() + 0.01) {
      EXPECT_EQ(s.distance > 0, exact > 0) << p.transpose();
      continue;
    }
    ++checked;
    if (exact > 0) ++checked_outside;
    EXPECT_NEAR(s.distance, exact, 0.5 * options.voxel_size) << p.transpose();
    EXPECT_TRUE(s.in_band);
  }
  EXPECT_GT(checked, 500);
  EXPECT_GT(checked_outside, 50);
}

TEST(SdfTest, GradientPointsOutwardWithUnitLength) {
  const TriangleMesh cylinder = MakeCylinder(1.0, 2.0, 128);
  SdfOptions options;
  options.voxel_size = 0.02;
  const auto field = SignedDistanceField::Build(cylinder, options, nullptr);
  const SignedDistanceField::Query query(*field);
  for (double angle = 0; angle < 6.28; angle += 0.5) {
    const Eigen::Vector3d radial(std::cos(angle), std::sin(angle), 0);
    // Within a voxel of the surface every corner of the lookup is in the 2-voxel bands: unit
    // length. At 1.5 voxels some corners read the band's edge: shorter, but still outward.
    for (double r : {0.97, 0.985, 1.015, 1.03}) {
      const SdfSample s = query.Evaluate(r * radial + Eigen::Vector3d(0, 0, 0.1));
      EXPECT_NEAR(s.distance, r - 1.0, 0.01);
      if (std::abs(r - 1.0) < 0.02) {
        EXPECT_TRUE(s.in_band);
        EXPECT_NEAR(s.gradient.norm(), 1, 0.05);
      } else {
        EXPECT_GT(s.gradient.norm(), 0.5);
      }
      EXPECT_GT(s.gradient.normalized().dot(radial), 0.98);
    }
  }
}

// The field is stored in OpenVDB leaves of 8³ voxels, and a lookup whose cell straddles two
// leaves reads its corners from both: the interpolant must still be one continuous function. Along
// lines through the band, a tenth of a voxel apart, it must not jump (where a line crosses a leaf
// boundary, every 8 voxels) and its gradient must match finite differences.
TEST(SdfTest, InterpolantIsContinuousAcrossLeafBoundaries) {
  const TriangleMesh cylinder = MakeCylinder(1.0, 2.0, 96);
  SdfOptions options;
  options.voxel_size = 0.02;
  options.exterior_band_voxels = 4;
  options.interior_band_relative = 0.025;  // 4.3 voxels: the diagonal is 2√3
  const auto field = SignedDistanceField::Build(cylinder, options, nullptr);
  const SignedDistanceField::Query query(*field);
  const double h = options.voxel_size;
  int compared = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
    // Lines along the axis through points near the side wall (x, y lines) or the caps (z line).
    const Eigen::Vector3d start = axis == 2 ? Eigen::Vector3d(0.313, 0.271, 0.9)
                                            : Eigen::Vector3d(0.013, 0.017, 0.357) - 1.05 * e +
                                                  0.0071 * Eigen::Vector3d::Unit((axis + 1) % 3);
    const double length = axis == 2 ? 0.2 : 0.15;
    SdfSample previous = query.Evaluate(start);
    for (double s = 0.1 * h; s <= length; s += 0.1 * h) {
      const Eigen::Vector3d p = start + s * e;
      const SdfSample sample = query.Evaluate(p);
      if (!sample.in_band || !previous.in_band) {
        previous = sample;
        continue;
      }
      ++compared;
      const double slope = std::max(std::abs(sample.gradient[axis]), std::abs(previous.gradient[axis]));
      EXPECT_LE(std::abs(sample.distance - previous.distance), 0.1 * h * slope * 1.01 + 1e-7)
          << "jump at " << p.transpose();
      const double eps = 1e-4 * h;
      const double fd =
          (query.Evaluate(p + eps * e).distance - query.Evaluate(p - eps * e).distance) / (2 * eps);
      EXPECT_NEAR(fd, sample.gradient[axis], 1e-3) << p.transpose();
      previous = sample;
    }
  }
  EXPECT_GT(compared, 120);
}

// A lookup finds its voxels through a table of the grid's 8³ blocks (a leaf, or the tile that
// fills the block) and through OpenVDB's accessor beyond the table. Every kind of cell reads the
// field: far outside (beyond every leaf), deep inside (interior tiles), straddling two leaves
// and within one.
TEST(SdfTest, LookupsReadTheFieldInLeavesTilesAndBeyond) {
  const Eigen::Vector3d size(2, 1, 0.5);
  const TriangleMesh box = MakeBox(size);
  SdfOptions options;
  options.voxel_size = 0.01;
  const auto field = SignedDistanceField::Build(box, options, nullptr);
  const SignedDistanceField::Query query(*field);
  for (const Eigen::Vector3d& far : {Eigen::Vector3d(5, 0, 0), Eigen::Vector3d(-3, 2, -7)}) {
    const SdfSample s = query.Evaluate(far);
    EXPECT_FALSE(s.in_band) << far.transpose();
    EXPECT_GE(s.distance, 0.98 * field->exterior_band()) << far.transpose();
  }
  for (const Eigen::Vector3d& deep : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.6, -0.2, 0.05)}) {
    const SdfSample s = query.Evaluate(deep);
    EXPECT_FALSE(s.in_band) << deep.transpose();
    EXPECT_LE(s.distance, -0.98 * field->interior_band()) << deep.transpose();
  }
  // Near the +x face, along y: cells in one leaf and cells across leaf boundaries (every 8 voxels).
  int straddling = 0, within = 0;
  for (double y = -0.4; y <= 0.4; y += 0.0037) {
    for (const double x : {0.996, 1.0, 1.004}) {
      const Eigen::Vector3d p(x, y, 0.0123);
      const SdfSample s = query.Evaluate(p);
      EXPECT_TRUE(s.in_band) << p.transpose();
      EXPECT_NEAR(s.distance, BoxSdf(p, size / 2), 0.5 * options.voxel_size) << p.transpose();
      const auto cell = static_cast<int>(std::floor(y / options.voxel_size));
      ((cell & 7) == 7 ? straddling : within) += 1;
    }
  }
  EXPECT_GT(straddling, 10);
  EXPECT_GT(within, 100);
}

// A field whose box holds more 8³ blocks than the lookup table may have (a thin rod along the
// diagonal of a large box, at a fine voxel) gets no table: its lookups go through OpenVDB's
// accessor and read the same field.
TEST(SdfTest, AFieldTooLargeForTheBlockTableIsReadThroughTheAccessor) {
  TriangleMesh rod = MakeCylinder(0.05, 17.0, 24);  // along z, centred
  const Eigen::Vector3d axis = Eigen::Vector3d::Ones().normalized();
  const Eigen::Matrix3d R =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  for (Eigen::Vector3d& v : rod.vertices) v = R * v;
  SdfOptions options;
  options.voxel_size = 0.01;  // the box is about 980 voxels a side: 2 M blocks
  const auto field = SignedDistanceField::Build(rod, options, nullptr);
  const SignedDistanceField::Query query(*field);
  const Eigen::Vector3d across = axis.cross(Eigen::Vector3d::UnitX()).normalized();
  for (double s = -7; s <= 7; s += 0.73) {
    for (const double r : {0.045, 0.05, 0.055}) {  // within half a voxel of the surface
      const Eigen::Vector3d p = s * axis + r * across;
      const SdfSample sample = query.Evaluate(p);
      EXPECT_TRUE(sample.in_band) << p.transpose();
      EXPECT_NEAR(sample.distance, r - 0.05, 0.005) << p.transpose();
    }
    const SdfSample far = query.Evaluate(s * axis + 1.0 * across);
    EXPECT_FALSE(far.in_band);
    EXPECT_GT(far.distance, 0);
  }
}

TEST(SdfTest, DefaultVoxelIsRelativeToSize) {
  const TriangleMesh box = MakeBox({300, 400, 0.1});  // diagonal 500.00001
  const auto field = SignedDistanceField::Build(box, SdfOptions{}, nullptr);
  EXPECT_NEAR(field->voxel_size(), box.Diagonal() / SdfOptions{}.resolution, 1e-9);
}

TEST(SdfTest, RealHoleIsRepairedAndWarned) {
  TriangleMesh box = MakeBox({2, 2, 2});
  box.faces.erase(box.faces.begin(), box.faces.begin() + 2);  // one side missing
  SdfOptions options;
  options.voxel_size = 0.05;
  options.interior_band_relative = 0.3;
  std::vector<std::string> warnings;
  const auto field = SignedDistanceField::Build(box, options, &warnings);
  EXPECT_TRUE(field->repaired());
  EXPECT_TRUE(field->sign_reliable());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("filled 1 boundary loops"), std::string::npos);
  EXPECT_LT(SignedDistanceField::Query(*field).Distance({0, 0, 0.5}), -0.4);
}

// Splits every triangle into four at its edge midpoints, `levels` times; shared edges share their
// midpoint, so a closed mesh stays closed.
TriangleMesh Subdivide(TriangleMesh mesh, int levels) {
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoints;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto next = static_cast<int>(mesh.vertices.size());
      const auto [it, inserted] = midpoints.try_emplace(key, next);
      if (inserted) mesh.vertices.push_back(0.5 * (mesh.vertices[a] + mesh.vertices[b]));
      return it->second;
    };
    std::vector<Eigen::Vector3i> faces;
    for (const Eigen::Vector3i& f : mesh.faces) {
      const int ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      faces.emplace_back(f[0], ab, ca);
      faces.emplace_back(ab, f[1], bc);
      faces.emplace_back(ca, bc, f[2]);
      faces.emplace_back(ab, bc, ca);
    }
    mesh.faces = std::move(faces);
  }
  return mesh;
}

TEST(SdfTest, AFinelyTessellatedMeshIsVoxelisedFromFewerTriangles) {
  const Eigen::Vector3d size(2, 1, 0.5);
  const TriangleMesh box = Subdivide(MakeBox(size), 5);  // 12 288 small coplanar triangles
  SdfOptions options;
  options.voxel_size = 0.02;
  const auto field = SignedDistanceField::Build(box, options, nullptr);
  EXPECT_TRUE(field->sign_reliable());
  EXPECT_LT(field->voxelised_triangles(), box.faces.size() / 10);
  const SignedDistanceField::Query query(*field);
  Rng rng(5);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-1.1, 1.1), rng.Uniform(-0.6, 0.6), rng.Uniform(-0.3, 0.3));
    const double exact = BoxSdf(p, size / 2);
    if (std::abs(exact) > field->exterior_band() - options.voxel_size) continue;
    ++checked;
    EXPECT_NEAR(query.Distance(p), exact, 0.5 * options.voxel_size) << p.transpose();
  }
  EXPECT_GT(checked, 200);
  // Coarser than a tenth of a triangle per voxel² of surface: voxelised as it is.
  const TriangleMesh coarse = Subdivide(MakeBox(size), 2);  // 192 triangles, 0.011 per voxel²
  EXPECT_EQ(SignedDistanceField::Build(coarse, options, nullptr)->voxelised_triangles(),
            coarse.faces.size());
}

TEST(SdfTest, SimplificationMovesACurvedFieldByAFractionOfAVoxel) {
  // 2048 sides, 0.003 apart at radius 1: far finer than the 0.02 voxel.
  const TriangleMesh cylinder = MakeCylinder(1.0, 2.0, 2048);
  SdfOptions full_options;
  full_options.voxel_size = 0.02;
  full_options.simplify_error_voxels = 0;
  SdfOptions options = full_options;
  options.simplify_error_voxels = 0.02;
  const auto full = SignedDistanceField::Build(cylinder, full_options, nullptr);
  const auto simplified = SignedDistanceField::Build(cylinder, options, nullptr);
  EXPECT_EQ(full->voxelised_triangles(), cylinder.faces.size());
  EXPECT_LT(simplified->voxelised_triangles(), cylinder.faces.size() / 4);
  EXPECT_TRUE(simplified->sign_reliable());
  const SignedDistanceField::Query a(*full), b(*simplified);
  for (double angle = 0; angle < 6.28; angle += 0.05) {
    for (const double r : {0.99, 0.995, 1.0, 1.005, 1.01}) {
      for (const double z : {-0.5, 0.0, 0.7}) {
        const Eigen::Vector3d p(r * std::cos(angle), r * std::sin(angle), z);
        EXPECT_NEAR(b.Distance(p), a.Distance(p), 0.1 * options.voxel_size) << p.transpose();
        EXPECT_NEAR(b.Distance(p), r - 1.0, 0.25 * options.voxel_size) << p.transpose();
      }
    }
  }
}

TEST(SdfTest, BadOptionsAreRefused) {
  SdfOptions options;
  options.simplify_error_voxels = -1;
  EXPECT_THROW(SignedDistanceField::Build(MakeBox({1, 1, 1}), options, nullptr),
               PreconditionError);
}

TEST(SdfTest, QueriesAreIndependentPerThread) {
  const auto field = SignedDistanceField::Build(MakeBox({1, 1, 1}), SdfOptions{}, nullptr);
  SignedDistanceField::Query a(*field);
  SignedDistanceField::Query b = SignedDistanceField::Query(*field);
  EXPECT_DOUBLE_EQ(a.Distance({0.49, 0, 0}), b.Distance({0.49, 0, 0}));
}

}  // namespace
}  // namespace assemble::geometry
