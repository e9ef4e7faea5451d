#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "assemble/common/error.h"
#include "assemble/io/assembly_loader.h"

namespace assemble::cli {

/// The options every verb that loads an assembly shares.
struct LoadArgs {
  std::string units;
  std::string up;
  std::size_t max_triangles = io::MeshReadOptions{}.max_triangles;
};

inline void AddLoadOptions(CLI::App* cmd, LoadArgs* args) {
  cmd->add_option("--units", args->units, "Length units of the input: m, cm, mm (overrides the input)");
  cmd->add_option("--up", args->up, "Up axis: +z (default), -y, x, or 0,0,1 (overrides the input)");
  cmd->add_option("--max-triangles", args->max_triangles,
                  "Refuse meshes with more triangles than this (default 1000000)");
}

inline io::LoadOptions ToLoadOptions(const LoadArgs& args) {
  io::LoadOptions options;
  if (!args.units.empty()) {
    options.units = geometry::ParseUnits(args.units);
    if (!options.units) throw InputError("--units: expected m, cm or mm, got '" + args.units + "'");
  }
  if (!args.up.empty()) {
    options.up = io::ParseUpAxis(args.up);
    if (!options.up) throw InputError("--up: expected +z, -y, x or three numbers, got '" + args.up + "'");
  }
  options.mesh.max_triangles = args.max_triangles;
  return options;
}

}  // namespace assemble::cli
