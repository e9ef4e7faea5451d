#include "assemble/disassembly/cage.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "assemble/common/log.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/sampling.h"
#include "assemble/geometry/sdf.h"
#include "assemble/geometry/winding_number.h"

namespace assemble::disassembly {
namespace {

constexpr double kCellsPerDiagonal = 128;      // grid resolution
constexpr std::int64_t kMaxCells = 1 << 22;    // coarser cells beyond this many
constexpr double kMaxBallRelative = 1.0 / 16;  // balls are capped at this share of the diagonal
constexpr std::size_t kMaxBalls = 6;           // balls tried per part
constexpr double kMinBallCells = 2;            // smaller balls close no gap the grid can see

// Squared Euclidean distance transform along one line (Felzenszwalb and Huttenlocher, "Distance
// Transforms of Sampled Functions", 2012): d[i] = min_j (i - j)^2 + f[j]. `v`, `z` are scratch.
void DistanceTransform1D(std::vector<double>& f, std::vector<double>& d, std::vector<int>& v,
                         std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    double s = -kInf;
    while (k >= 0) {
      const int p = v[k];
      s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * (q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -kInf : s;
    z[k + 1] = kInf;
  }
  for (int q = 0, j = 0; q < n; ++q) {
    if (k < 0) {
      d[q] = kInf;
      continue;
    }
    while (z[j + 1] < q) ++j;
    const double dq = q - v[j];
    d[q] = dq * dq + f[v[j]];
  }
}

// Squared distance (in cells, centre to centre) from every cell of a box of `size` cells to the
// nearest cell with seed[i] set; infinity when there is none.
std::vector<double> SquaredDistances(const std::vector<std::uint8_t>& seed,
                                     const Eigen::Vector3i& size) {
  const std::int64_t total = static_cast<std::int64_t>(size.x()) * size.y() * size.z();
  std::vector<double> g(static_cast<std::size_t>(total));
  for (std::int64_t i = 0; i < total; ++i) {
    g[i] = seed[i] ? 0.0 : std::numeric_limits<double>::infinity();
  }
  const int longest = size.maxCoeff();
  std::vector<double> f(longest), d(longest), z(longest + 1);
  std::vector<int> v(longest);
  const std::int64_t stride[3] = {1, size.x(), static_cast<std::int64_t>(size.x()) * size.y()};
  for (int axis = 0; axis < 3; ++axis) {
    const int n = size[axis];
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    f.resize(n);
    d.resize(n);
    v.resize(n);
    z.resize(n + 1);
    for (int j = 0; j < size[b]; ++j) {
      for (int i = 0; i < size[a]; ++i) {
        const std::int64_t base = i * stride[a] + j * stride[b];
        for (int q = 0; q < n; ++q) f[q] = g[base + q * stride[axis]];
        DistanceTransform1D(f, d, v, z);
        for (int q = 0; q < n; ++q) g[base + q * stride[axis]] = d[q];
      }
    }
  }
  return g;
}

}  // namespace

CageGrid::CageGrid(const geometry::Assembly& assembly, bool has_table, const Eigen::Vector3d& up,
                   double table_height)
    : has_table_(has_table), up_(up.normalized()), table_height_(table_height) {
  const Eigen::AlignedBox3d bounds = assembly.Bounds();
  const double diagonal = bounds.diagonal().norm();
  const std::size_t n = assembly.num_parts();
  assembly_ = &assembly;
  parts_.resize(n);
  built_ = std::make_unique<std::once_flag[]>(n);
  if (!(diagonal > 0) || !std::isfinite(diagonal)) return;
  max_ball_ = kMaxBallRelative * diagonal;
  h_ = diagonal / kCellsPerDiagonal;
  while (true) {
    pad_ = static_cast<int>(std::ceil(max_ball_ / h_)) + 2;
    const Eigen::Vector3d extent = bounds.sizes() / h_ + Eigen::Vector3d::Constant(2.0 * pad_);
    dims_ = extent.array().ceil().cast<int>();
    if (static_cast<std::int64_t>(dims_.x()) * dims_.y() * dims_.z() <= kMaxCells) break;
    h_ *= 1.25;
  }
  origin_ = bounds.min() - pad_ * h_ * Eigen::Vector3d::Ones();
}

const CageGrid::PartCells& CageGrid::Cells(std::size_t part) const {
  std::call_once(built_[part], [&] { Build(part); });
  return parts_[part];
}

const std::vector<CageGrid::Ball>& CageGrid::balls(std::size_t part) const {
  return Cells(part).balls;
}

void CageGrid::Build(std::size_t i) const {
  if (!(h_ > 0)) return;
  const geometry::Assembly& assembly = *assembly_;
  const double max_ball = max_ball_;
  const auto cell_of = [this](const Eigen::Vector3d& p_W) {
    return ((p_W - origin_) / h_).array().floor().cast<int>().matrix().eval();
  };

  PartCells& pc = parts_[i];
  const geometry::Part& part = assembly.part(i);
  const geometry::PartGeometry& geometry = assembly.geometry(i);
  const Eigen::AlignedBox3d box_W = geometry::TransformedBox(part.mesh.Bounds(), part.X_WP);
  // The part's own cells (its box), then the distance transform's box: that plus the margin.
  const Eigen::Vector3i own_lo = cell_of(box_W.min()).cwiseMax(0);
  const Eigen::Vector3i own_hi = (cell_of(box_W.max()) + Eigen::Vector3i::Ones()).cwiseMin(dims_);
  pc.lo = (own_lo - Eigen::Vector3i::Constant(pad_)).cwiseMax(0);
  const Eigen::Vector3i hi = (own_hi + Eigen::Vector3i::Constant(pad_)).cwiseMin(dims_);
  pc.size = hi - pc.lo;
  const std::int64_t total = static_cast<std::int64_t>(pc.size.x()) * pc.size.y() * pc.size.z();
  if (total <= 0) return;
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(total), 0);
  const auto mark = [&](const Eigen::Vector3d& p_W) {
    if (const std::int64_t l = pc.Local(cell_of(p_W)); l >= 0) occupied[l] = 1;
  };
  const Eigen::Isometry3d X_PW = part.X_WP.inverse();
  // Cells that hold a point of the part: its surface samples (about four per cell of area) and
  // vertices, then, for a closed part, the cells whose centre is inside.
  const double area = part.mesh.SurfaceArea();
  const auto count =
      static_cast<std::size_t>(std::clamp(4 * area / (h_ * h_), 4000.0, 400000.0));
  for (const Eigen::Vector3d& p : geometry::SampleSurfaceUniform(part.mesh, count, i + 7).points) {
    mark(part.X_WP * p);
  }
  for (const Eigen::Vector3d& v : part.mesh.vertices) mark(part.X_WP * v);
  const bool closed = part.mesh_report.topology.watertight();
  std::vector<std::uint8_t> inside;
  if (closed) {
    inside.assign(static_cast<std::size_t>(total), 0);
    const geometry::SignedDistanceField::Query query(geometry.sdf());
    for (int z = own_lo.z(); z < own_hi.z(); ++z) {
      for (int y = own_lo.y(); y < own_hi.y(); ++y) {
        for (int x = own_lo.x(); x < own_hi.x(); ++x) {
          if (query.Distance(X_PW * Center(x, y, z)) < 0) {
            const std::int64_t l = pc.Local({x, y, z});
            occupied[l] = 1;
            inside[l] = 1;
          }
        }
      }
    }
  }
  const std::vector<double> squared = SquaredDistances(occupied, pc.size);
  pc.squared.resize(squared.size());
  for (std::size_t k = 0; k < squared.size(); ++k) {
    pc.squared[k] = static_cast<std::uint16_t>(std::min(squared[k], 65535.0));
  }
  if (!closed) return;
  // Ball centres: the inside cells deepest by the grid (squared distance to a cell whose centre
  // is outside), spread apart, each then measured exactly against the mesh.
  std::vector<std::uint8_t> outside(inside.size());
  for (std::size_t k = 0; k < inside.size(); ++k) outside[k] = inside[k] ? 0 : 1;
  const std::vector<double> depth = SquaredDistances(outside, pc.size);
  std::vector<std::pair<double, std::int64_t>> candidates;
  for (std::int64_t k = 0; k < total; ++k) {
    if (inside[k] && depth[k] >= kMinBallCells * kMinBallCells) candidates.push_back({depth[k], k});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<Eigen::Vector3i> picked;
  for (const auto& [d2, k] : candidates) {
    if (pc.balls.size() >= kMaxBalls) break;
    const std::int64_t row = pc.size.x(), slab = row * pc.size.y();
    const Eigen::Vector3i c = pc.lo + Eigen::Vector3i(static_cast<int>(k % row),
                                                      static_cast<int>((k / row) % pc.size.y()),
                                                      static_cast<int>(k / slab));
    const double separation = std::max(3.0, 0.5 * std::sqrt(d2));
    if (std::any_of(picked.begin(), picked.end(), [&](const Eigen::Vector3i& o) {
          return (o - c).cast<double>().norm() < separation;
        })) {
      continue;
    }
    picked.push_back(c);
    Ball ball;
    ball.center_W = Center(c.x(), c.y(), c.z());
    const Eigen::Vector3d c_P = X_PW * ball.center_W;
    // The centre must be inside (the winding number agrees with the field) and the ball is the
    // largest about it that the surface does not cross.
    if (geometry::WindingNumber(part.mesh, c_P) < 0.5) continue;
    ball.radius = std::min(max_ball, geometry::PointToSurfaceDistance(
                                         geometry.collision_mesh(), c_P));
    ball.cell = Index(c.x(), c.y(), c.z());
    if (ball.radius >= kMinBallCells * h_) pc.balls.push_back(ball);
  }
  std::stable_sort(pc.balls.begin(), pc.balls.end(),
                   [](const Ball& a, const Ball& b) { return a.radius > b.radius; });
}

std::optional<PartSet> CageGrid::Caged(std::size_t part, PartSet others, double slack) const {
  if (part >= parts_.size() || Cells(part).balls.empty()) return std::nullopt;
  struct Obstacle {
    std::size_t index;
    const PartCells* cells;
  };
  std::vector<Obstacle> obstacles;
  for (std::size_t q : Members(others & ~Bit(part))) {
    if (q < parts_.size() && !Cells(q).squared.empty()) obstacles.push_back({q, &parts_[q]});
  }
  const double up_extent = 0.5 * h_ * up_.cwiseAbs().sum();  // largest rise of up·x in a cell
  std::vector<std::uint8_t> state(static_cast<std::size_t>(dims_.prod()), 0);  // 1 free, 2 not
  std::vector<std::int64_t> touched, stack;
  for (const Ball& ball : parts_[part].balls) {
    // A point of a cell is at most the centre distance plus h√3 from the nearest occupied cell's
    // point of the part: the cell is ruled out when that is below the ball's clearance.
    const double reach = (ball.radius - slack) / h_ - std::sqrt(3.0);
    if (reach <= 0) continue;
    const double reach2 = reach * reach;
    const double floor = table_height_ + ball.radius - slack;  // lowest centre over the table
    for (std::int64_t k : touched) state[k] = 0;
    touched.clear();
    PartSet blockers = 0;
    const auto free = [&](int x, int y, int z) {
      if (has_table_ && up_.dot(Center(x, y, z)) + up_extent < floor) return false;
      for (const Obstacle& o : obstacles) {
        const std::int64_t k = o.cells->Local({x, y, z});
        if (k < 0) continue;
        if (o.cells->squared[static_cast<std::size_t>(k)] < reach2) {
          blockers |= Bit(o.index);
          return false;
        }
      }
      return true;
    };
    const Eigen::Vector3i start = Cell(ball.cell);
    // The others overlap the part here: no proof from this ball.
    if (!free(start.x(), start.y(), start.z())) continue;
    blockers = 0;
    state[ball.cell] = 1;
    touched.push_back(ball.cell);
    stack.assign(1, ball.cell);
    bool escaped = false;
    while (!stack.empty() && !escaped) {
      const std::int64_t k = stack.back();
      stack.pop_back();
      const Eigen::Vector3i cell = Cell(k);
      const int x = cell.x(), y = cell.y(), z = cell.z();
      if (x == 0 || y == 0 || z == 0 || x == dims_.x() - 1 || y == dims_.y() - 1 ||
          z == dims_.z() - 1) {
        escaped = true;
        break;
      }
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const std::int64_t j = Index(x + dx, y + dy, z + dz);
            if (state[j] != 0) continue;
            touched.push_back(j);
            if (free(x + dx, y + dy, z + dz)) {
              state[j] = 1;
              stack.push_back(j);
            } else {
              state[j] = 2;
            }
          }
        }
      }
    }
    log::Debug("cage part {} ball r {:.3g} ({:.2f} cells) reach {:.2f}: {} after {} cells", part,
               ball.radius, ball.radius / h_, reach, escaped ? "escaped" : "caged", touched.size());
    if (!escaped) return blockers;
  }
  return std::nullopt;
}

}  // namespace assemble::disassembly
