#include "talus/io/plot.hpp"

#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <stdexcept>
#include <sys/wait.h>
#include <unistd.h>

#include "talus/core/files.hpp"
#include "talus/plot_scripts.hpp"  // generated from scripts/plots/*.py (src/talus/CMakeLists.txt)

namespace talus::io {

namespace fs = std::filesystem;

namespace {

std::string quoted(const std::string& s) {  // for /bin/sh: '...', with ' as '\''
    std::string q(1, '\'');
    for (char c : s) {
        if (c == '\'')
            q.append("'\\''");
        else
            q.push_back(c);
    }
    q.push_back('\'');
    return q;
}

int shell(const std::string& command) {
    const int rc = std::system(command.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// The first of $TALUS_PYTHON, python3 on the PATH and the system's /usr/bin/python3 (a
/// virtual environment or pyenv on the PATH may lack matplotlib) that imports matplotlib.
std::string python_with_matplotlib() {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("TALUS_PYTHON"); env && *env) candidates.emplace_back(env);
    candidates.emplace_back("python3");
    candidates.emplace_back("/usr/bin/python3");
    for (const auto& py : candidates)
        if (shell(quoted(py) + " -c 'import matplotlib' >/dev/null 2>&1") == 0) return py;
    return {};
}

}  // namespace

void run_plot_script(const std::string& name, const fs::path& out, const std::string& table, const std::vector<std::string>& args) {
    const char* text = plot_script(name);
    if (!text) throw std::logic_error("no plot script named " + name);
    const std::string python = python_with_matplotlib();
    if (python.empty())
        throw std::runtime_error(
            "plots need python3 with matplotlib, which is not installed; scripts/install-deps.sh installs it (Debian: python3-matplotlib)");
    const fs::path dir = fs::temp_directory_path() / fmt::format("talus_plot_{}", ::getpid());
    fs::create_directories(dir);
    const fs::path script = dir / (name + ".py"), partial = dir / ("plot" + out.extension().string());
    write_file_atomically(script, text);
    write_file_atomically(dir / "table.csv", table);
    std::string command =
        quoted(python) + " " + quoted(script.string()) + " " + quoted(partial.string()) + " " + quoted((dir / "table.csv").string());
    for (const auto& a : args) command += " " + quoted(a);
    command += " 2>" + quoted((dir / "stderr.txt").string());
    const int rc = shell(command);
    std::string err;
    if (rc != 0) {
        std::ifstream in(dir / "stderr.txt");
        err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    if (rc == 0) {
        std::error_code ec;
        fs::rename(partial, out, ec);
        if (ec) write_file_atomically(out, read_file(partial));  // another file system: still whole or absent
    }
    fs::remove_all(dir);
    if (rc != 0) throw std::runtime_error(fmt::format("the plot script {} failed (exit code {}): {}", name, rc, err));
}

}  // namespace talus::io
