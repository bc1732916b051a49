#pragma once
// Progress line for long runs: simulated time, steps/s and ETA, redrawn in place on a terminal;
// silent when stderr is not a terminal (logs, CI, pipes).
#include <chrono>
#include <string>

namespace talus {

class Progress {
public:
    Progress(double end_time, bool enabled);
    /// Redraws at most twice a second.
    void update(double time, long long steps, double particles);
    void finish();
    static bool stderr_is_terminal();

private:
    double m_end;
    bool m_enabled;
    bool m_drawn = false;
    std::chrono::steady_clock::time_point m_start, m_last;
    long long m_start_steps = -1;
    double m_start_time = 0;
};

std::string format_duration(double seconds);

}  // namespace talus
