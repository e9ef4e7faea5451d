#pragma once

#include <filesystem>
#include <string_view>

namespace assemble::io {

/// Writes `content` to `path` through a temporary file in the same folder and a rename, so that
/// an interrupted or failed write never leaves a half-written file behind. Creates missing parent
/// folders. Throws InputError naming the path when it cannot be written.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view content);

}  // namespace assemble::io
