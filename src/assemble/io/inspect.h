#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "assemble/geometry/assembly.h"
#include "assemble/io/assembly_loader.h"

namespace assemble::io {

struct InspectOptions {
  /// Parts closer than this (fraction of the assembly diagonal) count as touching.
  double touch_tolerance_relative = 1e-4;
  /// Overlap up to this depth (fraction of the diagonal) is reported as touching: faceted curved
  /// surfaces that fit exactly overlap by their chord error.
  double overlap_tolerance_relative = 1e-3;
  /// A pair overlapping deeper than the larger of these two makes the assembly unusable (such
  /// overlaps come from wrong poses or units): this fraction of the thinner part's smallest
  /// bounding-box extent, and `penetration_tolerance_assembly_relative` of the assembly diagonal.
  /// Shallower overlaps (faceting, thread flanks, sloppy models) are warnings and accepted.
  double penetration_tolerance_relative = 0.1;
  double penetration_tolerance_assembly_relative = 0.01;
};

struct PartSummary {
  std::string id;
  std::string mesh;
  std::size_t triangles = 0;
  std::size_t vertices = 0;
  bool watertight = false;
  std::size_t open_edges = 0;
  std::size_t nonmanifold_edges = 0;
  std::size_t shells = 0;
  double volume = 0;
  std::string mass_method;
  Eigen::Vector3d center_of_mass_W = Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d bounds_W;
  std::vector<std::string> warnings;
};

struct PairSummary {
  std::string a, b;
  bool interpenetrating = false;  ///< deeper than the overlap tolerance
  double penetration_depth = 0;   ///< deepest point of one surface inside the other (SDF-measured)
  double distance = 0;            ///< separation (0 when in contact)
  double allowed_depth = 0;       ///< the pair's penetration tolerance
};

struct InspectReport {
  std::string name;
  std::string format;
  std::string units;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Eigen::AlignedBox3d bounds_W;
  double diagonal = 0;
  double touch_tolerance = 0;
  double overlap_tolerance = 0;
  double penetration_tolerance_relative = 0;
  double penetration_tolerance_assembly_relative = 0;
  std::vector<PartSummary> parts;
  std::vector<PairSummary> contacts;  ///< pairs that touch or interpenetrate
  /// Empty when usable; otherwise the reason (the first pair overlapping beyond the tolerance).
  std::string problem;
  std::vector<std::string> warnings;  ///< assembly-level (interpenetrating pairs within tolerance)
  bool usable() const { return problem.empty(); }
};

/// Summarises every part and finds the pairs in contact at the assembled pose (pairs checked in
/// parallel; the report is the same for any number of threads).
InspectReport Inspect(const LoadedAssembly& loaded, const InspectOptions& options = {});

/// The report as an aligned text table (what `assemble inspect` prints).
std::string FormatInspectReport(const InspectReport& report);
/// The report as JSON (format "assemble-inspect/1", documented in docs/formats.md).
std::string InspectReportToJson(const InspectReport& report);

}  // namespace assemble::io
