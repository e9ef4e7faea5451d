#include "assemble/io/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "assemble/common/error.h"

namespace assemble::io {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path, std::string_view content) {
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  if (ec) {
    throw InputError(fmt::format("{}: cannot create the folder: {}", path.parent_path().string(),
                                 ec.message()));
  }
  const fs::path temporary = path.string() + fmt::format(".tmp{}", static_cast<long>(getpid()));
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string() + ": cannot open for writing");
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temporary, ec);
      throw InputError(path.string() + ": write failed (disk full?)");
    }
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw InputError(fmt::format("{}: cannot replace the file: {}", path.string(), ec.message()));
  }
}

}  // namespace assemble::io
