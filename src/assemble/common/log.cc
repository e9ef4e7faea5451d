#include "assemble/common/log.h"

#include <atomic>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace assemble::log {
namespace {

std::atomic<Level> g_level{Level::kWarn};

spdlog::logger& Logger() {
  static const std::shared_ptr<spdlog::logger> logger = [] {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto result = std::make_shared<spdlog::logger>("assemble", sink);
    result->set_pattern("%^%l%$: %v");
    result->set_level(spdlog::level::trace);
    return result;
  }();
  return *logger;
}

}  // namespace

void SetLevel(Level level) { g_level = level; }
Level GetLevel() { return g_level; }

void Write(Level level, std::string_view message) {
  if (level < g_level.load()) return;
  switch (level) {
    case Level::kDebug: Logger().debug("{}", message); break;
    case Level::kInfo: Logger().info("{}", message); break;
    case Level::kWarn: Logger().warn("{}", message); break;
    case Level::kError: Logger().error("{}", message); break;
    case Level::kOff: break;
  }
}

}  // namespace assemble::log
