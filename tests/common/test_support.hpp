#pragma once
// Helpers shared by the tests: build a simulation from TOML text, step it, run the CLI.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <thread>
#include <unistd.h>
#include <vector>
#include <fstream>
#include <iterator>
#include <sstream>
#include <sys/wait.h>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "talus/core/json.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/region.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::test {

inline std::filesystem::path temp_dir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("talus_test_" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

inline scenario::Scenario parse(const std::string& toml, const std::filesystem::path& dir = std::filesystem::temp_directory_path()) {
    return scenario::parse_scenario_text(toml, "test.toml", dir);
}

/// Locates a region's errors in "test.toml", for Region constructed outside a scenario.
inline scenario::Region::Locator locator() {
    return [](const std::string& key, std::string message) { return Diagnostic{"test.toml", 0, 0, "region." + key, std::move(message)}; };
}

inline scenario::BuiltSimulation build(const std::string& toml, int threads = 1) {
    auto sim = scenario::build_simulation(parse(toml), threads);
    sim.solver.initialize();
    return sim;
}

inline void run_for(dem::Solver& s, double seconds) {
    const auto steps = static_cast<long long>(seconds / s.settings.dt + 0.5);
    for (long long k = 0; k < steps; ++k) s.step();
}

/// Runs `sc` into `dir`, stopped at `stop_at` [s] (it must stop there, not end), then resumes
/// it there with the same options; returns the resumed run's result.
inline run::RunResult run_stopped_and_resumed(scenario::Scenario sc, const std::filesystem::path& dir, run::RunOptions opt, double stop_at) {
    sc.output.dir = dir.string();
    opt.stop_at = stop_at;
    EXPECT_EQ(run::run_scenario(sc, opt).stopped_by, "interrupted") << "stopped at " << stop_at << " s";
    opt.stop_at.reset();
    return run::resume_run(dir, opt);
}

/// Runs the talus program; returns its exit code. Output goes to `log`.
inline int run_cli(const std::string& args, const std::filesystem::path& log) {
    const std::string cmd = std::string(TALUS_EXE) + " " + args + " > " + log.string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// The talus program as a child process, with limits set in the child (address space, file
/// size) and output to a log: for tests of signals, locks, full disks and memory limits.
struct ProcessLimits {
    std::uint64_t memory = 0;     // RLIMIT_AS [bytes]; 0: none
    std::uint64_t file_size = 0;  // RLIMIT_FSIZE [bytes] (writes beyond fail with EFBIG); 0: none
    std::filesystem::path cwd;    // empty: the test's
};

inline ProcessLimits memory_limit(std::uint64_t bytes) {
    ProcessLimits l;
    l.memory = bytes;
    return l;
}
inline ProcessLimits file_size_limit(std::uint64_t bytes) {
    ProcessLimits l;
    l.file_size = bytes;
    return l;
}
inline ProcessLimits in_directory(const std::filesystem::path& cwd) {
    ProcessLimits l;
    l.cwd = cwd;
    return l;
}

class Process {
public:
    using Limits = ProcessLimits;
    Process(const std::vector<std::string>& args, const std::filesystem::path& log, const Limits& limits = Limits{}) {
        m_start = std::chrono::steady_clock::now();
        m_pid = ::fork();
        if (m_pid == 0) {
            if (!limits.cwd.empty() && ::chdir(limits.cwd.c_str()) != 0) ::_exit(120);
            if (limits.memory) {
                rlimit r{limits.memory, limits.memory};
                ::setrlimit(RLIMIT_AS, &r);
            }
            if (limits.file_size) {
                rlimit r{limits.file_size, limits.file_size};
                ::setrlimit(RLIMIT_FSIZE, &r);
                std::signal(SIGXFSZ, SIG_IGN);  // a write past the limit then fails with EFBIG instead of killing
            }
            const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            ::dup2(fd, 1);
            ::dup2(fd, 2);
            std::vector<char*> argv{const_cast<char*>(TALUS_EXE)};
            for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
            argv.push_back(nullptr);
            ::execv(TALUS_EXE, argv.data());
            ::_exit(127);
        }
    }
    Process(const Process&) = delete;
    ~Process() {
        if (!m_done) {
            ::kill(m_pid, SIGKILL);
            wait_for(10);
        }
    }
    pid_t pid() const { return m_pid; }
    /// Waits up to `seconds`; true when the process ended (then exit_code() or signal() says how).
    bool wait_for(double seconds) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        while (!m_done) {
            int status = 0;
            const pid_t r = ::waitpid(m_pid, &status, WNOHANG);
            if (r == m_pid) {
                m_done = true;
                m_exit = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
                m_signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
                m_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
                break;
            }
            if (std::chrono::steady_clock::now() >= until) return false;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        return true;
    }
    void signal(int sig) const { ::kill(m_pid, sig); }
    int exit_code() const { return m_exit; }
    int signal_number() const { return m_signal; }
    double seconds() const { return m_seconds; }

private:
    pid_t m_pid = -1;
    bool m_done = false;
    int m_exit = -1, m_signal = 0;
    double m_seconds = 0;
    std::chrono::steady_clock::time_point m_start;
};

/// Decodes base64 (the VTK writer's binary arrays).
inline std::string base64_decode(const std::string& in) {
    std::string out;
    int value = 0, bits = -8;
    for (char c : in) {
        const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        const char* at = std::strchr(table, c);
        if (c == '=' || !at || c == '\0') continue;
        value = (value << 6) + static_cast<int>(at - table);
        bits += 6;
        if (bits >= 0) {
            out.push_back(static_cast<char>((value >> bits) & 0xFF));
            bits -= 8;
        }
    }
    return out;
}

inline std::string read_file(const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A JSON file (summary.json, a --json output) parsed; an empty object where it is missing.
inline Json read_json(const std::filesystem::path& p) {
    const std::string text = read_file(p);
    return text.empty() ? Json::object() : Json::parse(text);
}

/// A CSV file's rows after its header, as numbers: the first `columns` fields of each row (all
/// of them when 0), for files whose later columns are text (final_particles.csv's groups).
inline std::vector<std::vector<double>> csv_numbers(const std::filesystem::path& file, std::size_t columns = 0) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    std::vector<std::vector<double>> rows;
    while (std::getline(in, line)) {
        std::vector<double> row;
        std::stringstream ss(line);
        for (std::string cell; (columns == 0 || row.size() < columns) && std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
        rows.push_back(row);
    }
    return rows;
}

/// Where the column `name` is in a CSV file's header (the header's size when it is not there).
inline std::size_t csv_column(const std::filesystem::path& file, const std::string& name) {
    std::ifstream in(file);
    std::string header;
    std::getline(in, header);
    std::stringstream ss(header);
    std::size_t index = 0;
    for (std::string cell; std::getline(ss, cell, ','); ++index)
        if (cell == name) return index;
    return index;
}

}  // namespace talus::test
