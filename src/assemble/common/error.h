#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace assemble {

/// Thrown when user input (a file, a folder, an option) cannot be used. The CLI turns it into a
/// one-line `error: ...` message and exit code 2. The message names the offending file and what is
/// wrong with it, e.g. `parts/bolt.obj:12: face references vertex 918 but the file has 900`.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// Thrown when a caller breaks a documented precondition of an API (a programming error in the
/// caller, not bad user data). The message holds the offending value.
class PreconditionError : public std::invalid_argument {
 public:
  explicit PreconditionError(const std::string& message) : std::invalid_argument(message) {}
};

namespace internal {
[[noreturn]] void AbortOnFailedDemand(const char* condition, const char* file, int line,
                                      const std::string& detail);
}  // namespace internal

}  // namespace assemble

/// Internal invariant: aborts with file:line when `condition` is false. Not for user input.
#define ASSEMBLE_DEMAND(condition)                                                    \
  do {                                                                                \
    if (!(condition)) {                                                               \
      ::assemble::internal::AbortOnFailedDemand(#condition, __FILE__, __LINE__, ""); \
    }                                                                                 \
  } while (false)

/// Throws InputError (bad input: the CLI prints it as one `error:` line, exit 2) unless
/// `condition` holds; the message is fmt::format(...) and should name the file.
#define ASSEMBLE_INPUT_UNLESS(condition, ...)                                 \
  do {                                                                        \
    if (!(condition)) throw ::assemble::InputError(fmt::format(__VA_ARGS__)); \
  } while (false)

/// Throws PreconditionError with a formatted message when `condition` is false.
#define ASSEMBLE_THROW_UNLESS(condition, ...)                                     \
  do {                                                                            \
    if (!(condition)) throw ::assemble::PreconditionError(fmt::format(__VA_ARGS__)); \
  } while (false)
