#include "medspring/core/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include "medspring/core/error.hpp"

namespace medspring {

spdlog::logger& logger() {
  static std::shared_ptr<spdlog::logger> instance = [] {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto log = std::make_shared<spdlog::logger>("medspring", sink);
    log->set_pattern("[%L] %v");
    log->set_level(spdlog::level::info);
    return log;
  }();
  return *instance;
}

void set_log_level(const std::string& level) {
  const auto parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off")
    throw InputError("--log-level " + level,
                     "unknown level; expected trace, debug, info, warn, error or off");
  logger().set_level(parsed);
}

}  // namespace medspring
