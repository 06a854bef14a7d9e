// One named spdlog logger per module ("scene", "nav", ...). The level comes from
// the LAW_LOG_LEVEL environment variable (trace, debug, info, warn, error, off).
#pragma once

#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace law::core {

// Returns the logger for `module`, creating it (stderr sink) on first use. Thread-safe.
std::shared_ptr<spdlog::logger> Logger(const std::string& module);

}  // namespace law::core
