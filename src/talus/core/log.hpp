#pragma once
// Logging to stderr through spdlog; one configuration call at program start.
#include <spdlog/spdlog.h>

namespace talus {
/// verbosity: 0 = warnings only, 1 = info (default), 2 = debug.
void configure_logging(int verbosity);
}  // namespace talus
