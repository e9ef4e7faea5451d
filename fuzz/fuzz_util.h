#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>

/// Helpers shared by the libFuzzer targets.
namespace assemble::fuzz {

/// A fresh folder under $TMPDIR (default /tmp), made with mkdtemp on first use, one per process,
/// and removed with its contents when the process exits normally.
const std::filesystem::path& ScratchDir();

/// Writes `size` bytes to `path`, replacing the file. Aborts when it cannot (a broken harness).
void WriteFile(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size);
void WriteFile(const std::filesystem::path& path, std::string_view text);

/// Reports a broken invariant of the code under test and aborts, which libFuzzer records as a
/// crash with the input that caused it.
[[noreturn]] void Fail(std::string_view what);

}  // namespace assemble::fuzz
