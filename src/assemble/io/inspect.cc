#include "assemble/io/inspect.h"

#include <algorithm>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "assemble/geometry/collision.h"
#include "assemble/geometry/penetration.h"
#include "assemble/io/json_util.h"

namespace assemble::io {
using geometry::Assembly;

namespace {

Eigen::AlignedBox3d WorldBounds(const geometry::Part& part) {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : part.mesh.vertices) box.extend(part.X_WP * v);
  return box;
}

}  // namespace

InspectReport Inspect(const LoadedAssembly& loaded, const InspectOptions& options) {
  const Assembly& assembly = loaded.assembly;
  InspectReport report;
  report.name = assembly.name();
  report.format = ToString(loaded.format);
  report.units = geometry::ToString(assembly.units());
  report.up = assembly.up();
  report.bounds_W = assembly.Bounds();
  report.diagonal = assembly.Diagonal();
  report.touch_tolerance = options.touch_tolerance_relative * report.diagonal;
  report.overlap_tolerance = options.overlap_tolerance_relative * report.diagonal;
  report.penetration_tolerance_relative = options.penetration_tolerance_relative;
  report.penetration_tolerance_assembly_relative = options.penetration_tolerance_assembly_relative;

  const std::size_t n = assembly.num_parts();
  report.parts.resize(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    const geometry::Part& part = assembly.part(i);
    PartSummary& s = report.parts[i];
    s.id = part.id;
    s.mesh = part.mesh_path.string();
    s.triangles = part.mesh.num_faces();
    s.vertices = part.mesh.num_vertices();
    const geometry::MeshTopology& t = part.mesh_report.topology;
    s.watertight = t.watertight();
    s.open_edges = t.open_edges;
    s.nonmanifold_edges = t.nonmanifold_edges;
    s.shells = t.shells;
    s.warnings = part.mesh_report.Warnings();
    const geometry::MassProperties& mass = assembly.geometry(i).mass_properties();
    s.volume = mass.volume;
    s.mass_method = geometry::ToString(mass.method);
    s.center_of_mass_W = part.X_WP * mass.center_of_mass;
    s.bounds_W = WorldBounds(part);
    for (const std::string& w : assembly.geometry(i).warnings()) s.warnings.push_back(w);
    assembly.geometry(i).collision_mesh();  // build the BVH here, in parallel
  });

  // Candidate pairs: world bounds within the touch tolerance of each other.
  std::vector<std::pair<std::size_t, std::size_t>> candidates;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      Eigen::AlignedBox3d a = report.parts[i].bounds_W;
      a.min().array() -= report.touch_tolerance;
      a.max().array() += report.touch_tolerance;
      if (a.intersects(report.parts[j].bounds_W)) candidates.emplace_back(i, j);
    }
  }
  std::vector<std::optional<PairSummary>> found(candidates.size());
  tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t k) {
    const auto [i, j] = candidates[k];
    const geometry::CollisionMesh& a = assembly.geometry(i).collision_mesh();
    const geometry::CollisionMesh& b = assembly.geometry(j).collision_mesh();
    const Eigen::Isometry3d& X_WA = assembly.part(i).X_WP;
    const Eigen::Isometry3d& X_WB = assembly.part(j).X_WP;
    PairSummary pair;
    pair.a = assembly.part(i).id;
    pair.b = assembly.part(j).id;
    // FCL finds whether the surfaces cross; the depth comes from the signed distance fields (FCL's
    // per-triangle-pair depth is unreliable on large or coplanar triangles).
    geometry::CollisionRequest request;
    request.compute_contacts = false;
    const bool crossing = geometry::Collide(a, X_WA, b, X_WB, request).collides;
    if (crossing || geometry::OneContainsTheOther(a, X_WA, b, X_WB)) {
      pair.penetration_depth =
          geometry::PenetrationDepth(assembly.geometry(i), X_WA, assembly.geometry(j), X_WB,
                                     4096);
      pair.allowed_depth = std::max(
          options.penetration_tolerance_relative * std::min(report.parts[i].bounds_W.sizes().minCoeff(),
                                                            report.parts[j].bounds_W.sizes().minCoeff()),
          options.penetration_tolerance_assembly_relative * report.diagonal);
      pair.interpenetrating = pair.penetration_depth > report.overlap_tolerance;
      found[k] = pair;
      return;
    }
    const geometry::DistanceResult distance = geometry::Distance(a, X_WA, b, X_WB);
    if (distance.distance <= report.touch_tolerance) {
      pair.distance = distance.distance;
      found[k] = pair;
    }
  });
  for (const std::optional<PairSummary>& pair : found) {
    if (!pair) continue;
    report.contacts.push_back(*pair);
    if (!pair->interpenetrating) continue;
    const bool too_deep = pair->penetration_depth > pair->allowed_depth;
    if (too_deep && report.problem.empty()) {
      report.problem = fmt::format(
          "parts '{}' and '{}' interpenetrate by {:.4g} ({}), more than the {:.4g} allowed: check "
          "the poses and units",
          pair->a, pair->b, pair->penetration_depth, report.units, pair->allowed_depth);
    } else if (!too_deep) {
      report.warnings.push_back(fmt::format(
          "parts '{}' and '{}' interpenetrate by {:.4g} ({}); accepted (under the {:.4g} allowed)",
          pair->a, pair->b, pair->penetration_depth, report.units, pair->allowed_depth));
    }
  }
  return report;
}

std::string FormatInspectReport(const InspectReport& r) {
  std::string out;
  const Eigen::Vector3d size = r.bounds_W.sizes();
  std::size_t id_width = 4;
  for (const PartSummary& p : r.parts) id_width = std::max(id_width, p.id.size());
  out += fmt::format("assembly   {} ({}), {} parts\n", r.name, r.format, r.parts.size());
  out += fmt::format("units      {}{}   up ({:g}, {:g}, {:g})\n", r.units,
                     r.units == "unknown" ? " (give --units m, cm or mm)" : "", r.up.x(), r.up.y(),
                     r.up.z());
  out += fmt::format("scale      {:.4g} x {:.4g} x {:.4g} {}, diagonal {:.4g}\n", size.x(), size.y(),
                     size.z(), r.units == "unknown" ? "units" : r.units, r.diagonal);
  out += "\n";
  out += fmt::format("{:<{}}  {:>9}  {:>12}  {:>6}  {:>11}  {:<12}  {}\n", "part", id_width,
                     "triangles", "watertight", "shells", "volume", "mass from", "bounding box");
  for (const PartSummary& p : r.parts) {
    const Eigen::Vector3d s = p.bounds_W.sizes();
    std::string watertight = "yes";
    if (!p.watertight) {
      watertight = p.open_edges > 0 ? fmt::format("no ({} open)", p.open_edges) : "no";
    }
    out += fmt::format("{:<{}}  {:>9}  {:>12}  {:>6}  {:>11.5g}  {:<12}  {:.4g} x {:.4g} x {:.4g}\n",
                       p.id, id_width, p.triangles, watertight, p.shells, p.volume, p.mass_method,
                       s.x(), s.y(), s.z());
  }
  out += "\n";
  if (r.contacts.empty()) {
    out += "no parts touch at the assembled pose\n";
  } else {
    out += fmt::format("{:<{}}  {:<{}}  {:<14}  {:>11}  {:>11}\n", "part", id_width, "part",
                       id_width, "contact", "depth", "gap");
    for (const PairSummary& c : r.contacts) {
      out += fmt::format("{:<{}}  {:<{}}  {:<14}  {:>11.4g}  {:>11.4g}\n", c.a, id_width, c.b,
                         id_width, c.interpenetrating ? "interpenetrate" : "touch",
                         c.penetration_depth, c.distance);
    }
    out += fmt::format("(touch: gap up to {:.3g} or overlap up to {:.3g}; depth measured on "
                       "signed distance fields)\n",
                       r.touch_tolerance, r.overlap_tolerance);
  }
  bool any_warning = false;
  for (const PartSummary& p : r.parts) {
    for (const std::string& w : p.warnings) {
      if (!any_warning) out += "\n";
      any_warning = true;
      out += fmt::format("warning: {}: {}\n", p.mesh, w);
    }
  }
  for (const std::string& w : r.warnings) {
    if (!any_warning) out += "\n";
    any_warning = true;
    out += fmt::format("warning: {}\n", w);
  }
  out += "\n";
  out += r.usable() ? "usable: yes\n" : "usable: no: " + r.problem + "\n";
  return out;
}

std::string InspectReportToJson(const InspectReport& r) {
  using nlohmann::json;
  json j;
  j["format"] = "assemble-inspect/1";
  j["name"] = r.name;
  j["input_format"] = r.format;
  j["units"] = r.units;
  j["up"] = internal::ToJson(r.up);
  j["bounds"] = {{"min", internal::ToJson(r.bounds_W.min())}, {"max", internal::ToJson(r.bounds_W.max())}};
  j["diagonal"] = r.diagonal;
  j["touch_tolerance"] = r.touch_tolerance;
  j["overlap_tolerance"] = r.overlap_tolerance;
  j["penetration_tolerance_relative"] = r.penetration_tolerance_relative;
  j["penetration_tolerance_assembly_relative"] = r.penetration_tolerance_assembly_relative;
  j["warnings"] = r.warnings;
  j["parts"] = json::array();
  for (const PartSummary& p : r.parts) {
    j["parts"].push_back({{"id", p.id},
                          {"mesh", p.mesh},
                          {"triangles", p.triangles},
                          {"vertices", p.vertices},
                          {"watertight", p.watertight},
                          {"open_edges", p.open_edges},
                          {"nonmanifold_edges", p.nonmanifold_edges},
                          {"shells", p.shells},
                          {"volume", p.volume},
                          {"mass_method", p.mass_method},
                          {"center_of_mass", internal::ToJson(p.center_of_mass_W)},
                          {"bounds",
                           {{"min", internal::ToJson(p.bounds_W.min())},
                            {"max", internal::ToJson(p.bounds_W.max())}}},
                          {"warnings", p.warnings}});
  }
  j["contacts"] = json::array();
  for (const PairSummary& c : r.contacts) {
    j["contacts"].push_back({{"parts", {c.a, c.b}},
                             {"kind", c.interpenetrating ? "interpenetrate" : "touch"},
                             {"penetration_depth", c.penetration_depth},
                             {"allowed_depth", c.allowed_depth},
                             {"distance", c.distance}});
  }
  j["usable"] = r.usable();
  if (!r.usable()) j["problem"] = r.problem;
  return j.dump(2) + "\n";
}

}  // namespace assemble::io
