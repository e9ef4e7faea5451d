#pragma once

// Procedural CAD blueprints for the learned sequencer's training corpus (`assemble generate`).
// Plain types only: OpenCASCADE stays inside the module's .cc files.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::generate {

/// Blueprint families. `kMix` puts two modules of the other families side by side on a pallet.
enum class Family { kPlates, kShaft, kBracket, kBox, kSlide, kGears, kMix };
const char* ToString(Family family);
/// Every family, in the order `--family all` cycles through them.
const std::vector<Family>& AllFamilies();
/// "plates", ..., "mix"; nullopt for anything else (including "all").
std::optional<Family> ParseFamily(const std::string& name);

/// One solid part, meshed in its assembled pose (mm, z up, the table at z = 0).
struct GeneratedPart {
  std::string id;    ///< unique in the blueprint; the mesh file's stem
  std::string kind;  ///< what it is: "base", "bolt", "washer", "nut", "gear", ...
  geometry::TriangleMesh mesh;
};

/// "`before` must be assembled before `after`", implied by the construction: while `after` is
/// present, `before` has no way out (it is enclosed by `after` and by parts that `after` locks).
struct Precedence {
  std::string before;
  std::string after;
  std::string reason;
};

struct Blueprint {
  std::string id;  ///< folder name: <family>-s<seed>-<index, 6 digits>
  Family family = Family::kPlates;
  std::uint64_t seed = 0;   ///< the run's seed
  std::uint64_t index = 0;  ///< k: the blueprint's place in the run
  std::string variant;      ///< which construction of the family (e.g. "t-slot", "plates+gears")
  /// Every removal the construction intends is a straight translation (false: an L-shaped slot
  /// needs two). Straight sweeps may still miss sequences in which a part swings about a single
  /// pin, which the planner's pushes find.
  bool straight_removals = true;
  /// Named dimensions and counts chosen for this blueprint (mm, counts), in build order.
  std::vector<std::pair<std::string, double>> parameters;
  std::vector<GeneratedPart> parts;
  std::vector<Precedence> precedence;
};

/// The largest part budget (GenerateOptions::max_parts).
inline constexpr int kMaxBlueprintParts = 20;

struct GenerateOptions {
  /// Tessellation: largest distance between the mesh and the true surface (mm), and the largest
  /// angle between neighbouring facets (radians). Radial clearances are at least 6 times the
  /// linear deflection, so faceting never closes a clearance.
  double linear_deflection = 0.04;
  double angular_deflection = 0.3;
  /// Part budget: each blueprint draws its own from 2 .. max_parts (2 .. kMaxBlueprintParts).
  /// A family keeps to its own minimum (a mix has at least 7 parts) and may go a part or two
  /// over its budget. The default gives the same blueprints as before the option existed.
  int max_parts = kMaxBlueprintParts;
};

/// Blueprint `index` of `family` for a run seeded `seed`: depends on nothing else, so the same
/// arguments give the same parts, meshes and bytes on any thread count.
Blueprint GenerateBlueprint(Family family, std::uint64_t seed, std::uint64_t index,
                            const GenerateOptions& options = {});

/// The blueprint's `blueprint.json` (format "assemble-blueprint/1", docs/formats.md).
std::string BlueprintJson(const Blueprint& blueprint);
/// A mesh as OBJ text (fixed precision, so it is byte-identical for equal meshes).
std::string MeshObj(const geometry::TriangleMesh& mesh, const std::string& comment);

/// Writes the blueprint as a plain assembly folder `folder` (one `<id>.obj` per part in its
/// assembled pose, plus `blueprint.json`): everything goes into a hidden temporary folder beside
/// it that is renamed into place, so `folder` is either complete or absent. Throws InputError
/// when it cannot be written.
void WriteBlueprint(const Blueprint& blueprint, const std::filesystem::path& folder);

struct CorpusOptions {
  std::string family = "mix";  ///< a family name, or "all" (blueprint k: AllFamilies()[k % 7])
  long long count = 0;         ///< blueprints to have in `out` (k = 0 .. count-1)
  std::uint64_t seed = 1;
  std::filesystem::path out;
  bool show_progress = false;
  GenerateOptions generate;
};

struct CorpusResult {
  std::size_t written = 0;
  std::size_t skipped = 0;  ///< already complete in `out` from an earlier run
  std::size_t parts = 0;    ///< parts in the blueprints written
  bool interrupted = false;
  double seconds = 0;
};

/// The family blueprint k of a run gets (the requested one, or the cycle for "all").
/// Throws InputError naming the option for an unknown family.
Family FamilyOf(const std::string& requested, std::uint64_t index);
/// The folder name of blueprint k.
std::string BlueprintId(Family family, std::uint64_t seed, std::uint64_t index);

/// Generates the blueprints 0 .. count-1 that `out` does not hold yet, in parallel (TBB),
/// each written atomically; stops early (keeping what is done) on Ctrl-C. Throws InputError for
/// bad options (unknown family, count <= 0, `out` not creatable or not writable).
CorpusResult GenerateCorpus(const CorpusOptions& options);

}  // namespace assemble::generate
