#include "talus/core/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace talus {
void configure_logging(int verbosity) {
    auto logger = spdlog::stderr_color_mt("talus");
    logger->set_pattern("[talus] %^%l%$: %v");
    logger->set_level(verbosity <= 0 ? spdlog::level::warn : (verbosity == 1 ? spdlog::level::info : spdlog::level::debug));
    spdlog::set_default_logger(logger);
}
}  // namespace talus
