#include "assemble/generate/generator.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <system_error>

#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/progress.h"
#include "assemble/common/rng.h"
#include "assemble/common/timer.h"
#include "assemble/generate/families.h"
#include "assemble/geometry/mesh_clean.h"

namespace assemble::generate {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "assemble-blueprint/1";

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// FNV-1a: a stable hash of the family name (std::hash is not specified across libraries).
std::uint64_t Fnv1a(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char ch : text) h = (h ^ ch) * 0x100000001b3ull;
  return h;
}

}  // namespace

const char* ToString(Family family) {
  switch (family) {
    case Family::kPlates:
      return "plates";
    case Family::kShaft:
      return "shaft";
    case Family::kBracket:
      return "bracket";
    case Family::kBox:
      return "box";
    case Family::kSlide:
      return "slide";
    case Family::kGears:
      return "gears";
    case Family::kMix:
      return "mix";
  }
  return "unknown";
}

const std::vector<Family>& AllFamilies() {
  static const std::vector<Family> families = {Family::kPlates, Family::kShaft, Family::kBracket,
                                               Family::kBox,    Family::kSlide, Family::kGears,
                                               Family::kMix};
  return families;
}

std::optional<Family> ParseFamily(const std::string& name) {
  for (Family f : AllFamilies()) {
    if (name == ToString(f)) return f;
  }
  return std::nullopt;
}

Family FamilyOf(const std::string& requested, std::uint64_t index) {
  if (requested == "all") return AllFamilies()[index % AllFamilies().size()];
  const std::optional<Family> family = ParseFamily(requested);
  if (!family) {
    throw InputError(fmt::format(
        "--family: unknown family '{}' (expected plates, shaft, bracket, box, slide, gears, mix or "
        "all)",
        requested));
  }
  return *family;
}

std::string BlueprintId(Family family, std::uint64_t seed, std::uint64_t index) {
  return fmt::format("{}-s{}-{:06d}", ToString(family), seed, index);
}

Blueprint GenerateBlueprint(Family family, std::uint64_t seed, std::uint64_t index,
                            const GenerateOptions& options) {
  Rng rng(SplitMix64(SplitMix64(seed) ^ SplitMix64(Fnv1a(ToString(family)) + index)));
  // The part budget spreads blueprints over 2..options.max_parts parts (2..20 by default); each
  // family keeps to its own minimum.
  ASSEMBLE_THROW_UNLESS(options.max_parts >= 2 && options.max_parts <= kMaxBlueprintParts,
                        "max_parts must be 2 to {}, got {}", kMaxBlueprintParts,
                        options.max_parts);
  const int max_parts =
      2 + static_cast<int>(rng.UniformIndex(static_cast<std::size_t>(options.max_parts - 1)));
  const internal::Module module = family == Family::kMix
                                      ? internal::BuildMix(rng, options.max_parts)
                                      : internal::BuildFamily(family, rng, max_parts);
  Blueprint bp;
  bp.id = BlueprintId(family, seed, index);
  bp.family = family;
  bp.seed = seed;
  bp.index = index;
  bp.variant = module.variant;
  bp.straight_removals = module.straight_removals;
  bp.parameters = module.parameters;
  bp.precedence = module.precedence;
  std::set<std::string> ids;
  for (const internal::CadPart& part : module.parts) {
    ASSEMBLE_DEMAND(ids.insert(part.id).second);
    bp.parts.push_back({part.id, part.kind,
                        cad::Tessellate(part.solid, options.linear_deflection,
                                        options.angular_deflection, bp.id + "/" + part.id)});
  }
  for (const Precedence& p : bp.precedence) {
    ASSEMBLE_DEMAND(ids.count(p.before) == 1 && ids.count(p.after) == 1);
  }
  return bp;
}

std::string BlueprintJson(const Blueprint& bp) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["id"] = bp.id;
  j["family"] = ToString(bp.family);
  j["variant"] = bp.variant;
  j["seed"] = bp.seed;
  j["index"] = bp.index;
  j["straight_line_removals"] = bp.straight_removals;
  j["units"] = "mm";
  j["up"] = {0, 0, 1};
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  for (const auto& [name, value] : bp.parameters) params[name] = value;
  j["parameters"] = params;
  nlohmann::ordered_json parts = nlohmann::ordered_json::array();
  for (const GeneratedPart& p : bp.parts) {
    parts.push_back({{"id", p.id},
                     {"kind", p.kind},
                     {"mesh", p.id + ".obj"},
                     {"triangles", p.mesh.num_faces()},
                     {"volume", geometry::SignedVolume(p.mesh)}});
  }
  j["parts"] = parts;
  nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
  nlohmann::ordered_json reasons = nlohmann::ordered_json::array();
  for (const Precedence& p : bp.precedence) {
    pairs.push_back({p.before, p.after});
    reasons.push_back(p.reason);
  }
  j["precedence"] = pairs;
  j["precedence_reasons"] = reasons;
  return j.dump(1) + "\n";
}

std::string MeshObj(const geometry::TriangleMesh& mesh, const std::string& comment) {
  std::string out = "# " + comment + "\n";
  out.reserve(out.size() + mesh.num_vertices() * 40 + mesh.num_faces() * 24);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    fmt::format_to(std::back_inserter(out), "v {:.5f} {:.5f} {:.5f}\n", v.x(), v.y(), v.z());
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    fmt::format_to(std::back_inserter(out), "f {} {} {}\n", f.x() + 1, f.y() + 1, f.z() + 1);
  }
  return out;
}

namespace {

void WriteFile(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path.string() + ": cannot open for writing");
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.flush();
  if (!out) throw InputError(path.string() + ": write failed (disk full?)");
}

std::atomic<std::uint64_t> temporary_counter{0};

}  // namespace

void WriteBlueprint(const Blueprint& bp, const fs::path& folder) {
  const fs::path parent = folder.has_parent_path() ? folder.parent_path() : fs::path(".");
  const fs::path temporary = parent / fmt::format(".tmp-{}-{}-{}", folder.filename().string(),
                                                  static_cast<long>(getpid()), temporary_counter++);
  std::error_code ec;
  fs::create_directories(temporary, ec);
  if (ec)
    throw InputError(
        fmt::format("{}: cannot create the folder: {}", temporary.string(), ec.message()));
  try {
    for (const GeneratedPart& p : bp.parts) {
      WriteFile(temporary / (p.id + ".obj"),
                MeshObj(p.mesh, fmt::format("{} part {} ({}), mm", bp.id, p.id, p.kind)));
    }
    WriteFile(temporary / "blueprint.json", BlueprintJson(bp));
    if (fs::exists(folder, ec)) {
      // Replace an older copy: move it aside first so the new one appears in one rename.
      const fs::path old = temporary.string() + "-old";
      fs::rename(folder, old, ec);
      if (ec)
        throw InputError(
            fmt::format("{}: cannot replace the folder: {}", folder.string(), ec.message()));
      fs::remove_all(old, ec);
    }
    fs::rename(temporary, folder, ec);
    if (ec)
      throw InputError(fmt::format("{}: cannot move the blueprint into place: {}", folder.string(),
                                   ec.message()));
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temporary, ignored);
    throw;
  }
}

CorpusResult GenerateCorpus(const CorpusOptions& options) {
  const Stopwatch clock;
  FamilyOf(options.family, 0);  // validates the name
  if (options.count <= 0)
    throw InputError(fmt::format("--count: must be positive, got {}", options.count));
  if (options.generate.max_parts < 2 || options.generate.max_parts > kMaxBlueprintParts) {
    throw InputError(fmt::format("--max-parts: must be 2 to {}, got {}", kMaxBlueprintParts,
                                 options.generate.max_parts));
  }
  if (options.out.empty()) throw InputError("-o: an output folder is required");
  std::error_code ec;
  if (fs::exists(options.out, ec) && !fs::is_directory(options.out, ec)) {
    throw InputError(options.out.string() + ": exists and is not a folder");
  }
  fs::create_directories(options.out, ec);
  if (ec)
    throw InputError(
        fmt::format("{}: cannot create the folder: {}", options.out.string(), ec.message()));
  if (access(options.out.c_str(), W_OK | X_OK) != 0) {
    throw InputError(options.out.string() + ": the folder is not writable");
  }
  // Leftovers of an interrupted run (a blueprint is complete only once renamed into place).
  for (fs::directory_iterator it(options.out, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().filename().string().starts_with(".tmp-")) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }

  CorpusResult result;
  std::vector<std::uint64_t> todo;
  for (long long k = 0; k < options.count; ++k) {
    const auto index = static_cast<std::uint64_t>(k);
    const fs::path folder =
        options.out / BlueprintId(FamilyOf(options.family, index), options.seed, index);
    if (fs::exists(folder / "blueprint.json", ec)) {
      ++result.skipped;
    } else {
      todo.push_back(index);
    }
  }
  std::mutex mutex;  // guards the bar, the counts and the first error
  std::optional<ProgressBar> bar;
  if (options.show_progress) bar.emplace("generate", todo.size());
  std::size_t done = 0;
  std::vector<std::string> errors(todo.size());
  std::vector<char> input_errors(todo.size(), 0);  // an InputError (e.g. the disk), not a bug
  tbb::parallel_for(std::size_t{0}, todo.size(), [&](std::size_t i) {
    if (InterruptRequested()) return;
    const std::uint64_t index = todo[i];
    const Family family = FamilyOf(options.family, index);
    std::size_t parts = 0;
    try {
      const Blueprint bp = GenerateBlueprint(family, options.seed, index, options.generate);
      WriteBlueprint(bp, options.out / bp.id);
      parts = bp.parts.size();
    } catch (const InputError& e) {
      errors[i] = e.what();
      input_errors[i] = 1;
    } catch (const std::exception& e) {
      errors[i] = fmt::format("{}: {}", BlueprintId(family, options.seed, index), e.what());
    }
    const std::lock_guard<std::mutex> lock(mutex);
    if (errors[i].empty()) {
      ++result.written;
      result.parts += parts;
    }
    ++done;
    if (bar) bar->Update(done);
  });
  if (bar) bar->Finish();
  result.interrupted = InterruptRequested();
  result.seconds = clock.ElapsedMs() / 1000;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    // The first failure in blueprint order; every other blueprint is written.
    if (errors[i].empty()) continue;
    if (input_errors[i]) throw InputError(errors[i]);
    throw std::runtime_error("generating " + errors[i]);
  }
  return result;
}

}  // namespace assemble::generate
