#pragma once

// Reading and writing one shard file (HDF5, layout in docs/formats.md). A shard holds whole
// blueprint records; the dataset writer also uses a one-record shard as each blueprint's work
// file. HDF5 stays inside shard.cc: this header has plain types only.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "assemble/dataset/sample.h"

namespace assemble::dataset::internal {

inline constexpr const char* kShardFormat = "assemble-dataset-shard/1";
/// The dataset's index: `<dir>/index.json`, format "assemble-dataset/1" (docs/formats.md).
inline constexpr const char* kIndexFormat = "assemble-dataset/1";
inline constexpr const char* kIndexFile = "index.json";

/// Writes `records` to `path` atomically (a temporary name in the same folder, then a rename), so
/// that a killed writer never leaves a half-written shard under `path`. `split` is stored as the
/// root attribute "split" ("train", "test", or "" for a work file). Throws InputError naming the
/// file when it cannot be written.
void WriteShard(const std::filesystem::path& path, const std::vector<const BlueprintRecord*>& records,
                const std::string& split);

/// Every record of a shard, in file order. Throws InputError naming the file when it is missing,
/// not HDF5, not a shard, or inconsistent (offsets out of range, shapes wrong).
std::vector<BlueprintRecord> ReadShard(const std::filesystem::path& path);

/// True for the temporary names WriteShard uses (left behind only by a killed writer).
bool IsShardTemporary(const std::filesystem::path& path);

}  // namespace assemble::dataset::internal
