#pragma once
/// @file log.hpp
/// @brief The library's logger: spdlog, to standard error, level settable by the application.

#include <spdlog/spdlog.h>

namespace medspring {

/// @brief The logger every stage writes to ("medspring", standard error).
spdlog::logger& logger();

/// @brief Sets the level: "trace", "debug", "info", "warn", "error" or "off".
/// @throws InputError on an unknown level name
void set_log_level(const std::string& level);

}  // namespace medspring
