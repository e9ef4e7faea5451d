#pragma once

// Internal to the generate module: the family builders, in OpenCASCADE solids (cad.h).

#include <string>
#include <utility>
#include <vector>

#include "assemble/common/rng.h"
#include "assemble/generate/cad.h"
#include "assemble/generate/generator.h"

namespace assemble::generate::internal {

struct CadPart {
  std::string id;
  std::string kind;
  cad::Solid solid;
};

/// A family's output before tessellation: parts in their assembled poses (mm, z up, resting on
/// z = 0), the precedence the construction implies, the dimensions chosen.
struct Module {
  std::string variant;
  /// Every removal the construction intends is a straight line (false: an L-shaped slot needs
  /// two moves, which only the planner's pushes find).
  bool straight_removals = true;
  std::vector<CadPart> parts;
  std::vector<Precedence> precedence;
  std::vector<std::pair<std::string, double>> parameters;

  void Add(std::string id, std::string kind, cad::Solid solid) {
    parts.push_back({std::move(id), std::move(kind), std::move(solid)});
  }
  void Before(const std::string& before, const std::string& after, std::string reason) {
    precedence.push_back({before, after, std::move(reason)});
  }
  void Param(std::string name, double value) { parameters.emplace_back(std::move(name), value); }
};

/// Builds one blueprint of `family` (not kMix: BuildMix) with at most about `max_parts` parts.
/// `mix_module`: a module of a mix (no L-slot variant, see BuildMix).
Module BuildFamily(Family family, Rng& rng, int max_parts, bool mix_module = false);
/// Two modules of different families side by side, each seated in a pocket of a common pallet.
Module BuildMix(Rng& rng, int max_parts);

}  // namespace assemble::generate::internal
