#include "assemble/common/error.h"

#include <cstdio>
#include <cstdlib>

namespace assemble::internal {

void AbortOnFailedDemand(const char* condition, const char* file, int line,
                         const std::string& detail) {
  std::fprintf(stderr, "internal error: %s:%d: failed condition '%s'%s%s\n", file, line, condition,
               detail.empty() ? "" : ": ", detail.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace assemble::internal
