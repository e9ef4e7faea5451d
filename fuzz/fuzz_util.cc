#include "fuzz/fuzz_util.h"

#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <system_error>

namespace assemble::fuzz {
namespace fs = std::filesystem;

namespace {

class ScopedScratchDir {
 public:
  ScopedScratchDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern =
        (fs::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") / "assemble-fuzz-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) Fail("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  ~ScopedScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace

const fs::path& ScratchDir() {
  static const ScopedScratchDir dir;
  return dir.path();
}

void WriteFile(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (size > 0) out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) Fail("cannot write " + path.string());
}

void WriteFile(const fs::path& path, std::string_view text) {
  WriteFile(path, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

void Fail(std::string_view what) {
  std::fprintf(stderr, "fuzz harness: %.*s\n", static_cast<int>(what.size()), what.data());
  std::abort();
}

}  // namespace assemble::fuzz
