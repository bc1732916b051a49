#include "talus/core/progress.hpp"

#include <cstdio>
#include <fmt/format.h>
#include <unistd.h>

namespace talus {

bool Progress::stderr_is_terminal() { return isatty(fileno(stderr)) != 0; }

Progress::Progress(double end_time, bool enabled) : m_end(end_time), m_enabled(enabled), m_start(std::chrono::steady_clock::now()), m_last(m_start) {}

std::string format_duration(double s) {
    if (!(s >= 0) || s > 1e8) return "--:--";
    const long long t = static_cast<long long>(s + 0.5);
    if (t >= 3600) return fmt::format("{}:{:02}:{:02}", t / 3600, (t / 60) % 60, t % 60);
    return fmt::format("{:02}:{:02}", t / 60, t % 60);
}

void Progress::update(double time, long long steps, double particles) {
    if (!m_enabled) return;
    const auto now = std::chrono::steady_clock::now();
    if (m_start_steps < 0) {
        m_start_steps = steps;
        m_start_time = time;
    }
    if (now - m_last < std::chrono::milliseconds(500)) return;
    m_last = now;
    const double wall = std::chrono::duration<double>(now - m_start).count();
    const double rate = wall > 0 ? static_cast<double>(steps - m_start_steps) / wall : 0;
    const double sim_rate = wall > 0 ? (time - m_start_time) / wall : 0;
    const double eta = sim_rate > 0 ? (m_end - time) / sim_rate : -1;
    std::fprintf(stderr, "\r[talus] t = %.4g / %.4g s (%3.0f%%) | %.3g steps/s, %.3g particle-steps/s | ETA %s   ", time, m_end, 100.0 * time / m_end,
                 rate, rate * particles, format_duration(eta).c_str());
    std::fflush(stderr);
    m_drawn = true;
}

void Progress::finish() {
    if (m_enabled && m_drawn) std::fprintf(stderr, "\n");
    m_drawn = false;
}

}  // namespace talus
