// What a run may write, replace and hold (issue 17): --overwrite only replaces directories talus
// wrote, errors found in the built model come before anything is written, one run per
// directory, a failed write stops the run with the last checkpoint kept, and a checkpoint that
// is damaged or whose inputs changed is refused by name.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <csignal>
#include <sys/mount.h>
#include <sys/resource.h>

#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/io/run_directory.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {

/// One sphere on a plane: quick to build and to run. `duration` long enough for a process that
/// a test stops by signal.
std::string one_ball(const std::string& duration = "0.05 s", const std::string& extra = "") {
    return R"(
[simulation]
duration = ")" +
           duration + R"("
threads = 1
[output]
dir = "out"
every = "0.01 s"
[checkpoint]
every = "0.01 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
restitution = 0.5
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[particle]]
position = [0, 0, 0.12]
radius = 0.1
material = "rock"
[[monitor]]
name = "ball"
target = { id = 0 }
)" + extra;
}

/// A lattice of 2,250 spheres falling on a floor: frames of 325 kB, checkpoints of 1.8 MB.
std::string many_balls(const std::string& extra = "") {
    return R"(
[simulation]
duration = "0.2 s"
threads = 1
[output]
dir = "out"
every = "0.02 s"
[checkpoint]
every = "0.02 s"
keep = 2
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
restitution = 0.5
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
name = "heap"
material = "rock"
region = { kind = "box", min = [0, 0, 0.2], max = [1.5, 1.5, 1.2] }
fill = { kind = "lattice", packing = "cubic", radius = 0.05 }
)" + extra;
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

int talus_cli(const std::string& args, const fs::path& log) { return test::run_cli(args, log); }

/// Every file under `dir`, with its content, for "nothing was touched" checks.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = test::read_file(e.path());
    return out;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// "file:line:column: key" of where `value` is written in `text` (1-based, as the errors say).
std::string where(const std::string& file, const std::string& text, const std::string& value, const std::string& key) {
    const auto at = text.find(value);
    const auto line_start = text.rfind('\n', at) + 1;
    return fmt::format("{}:{}:{}: {}", file, std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n') + 1, at - line_start + 1,
                       key);
}

}  // namespace

TEST(OutputSafety, OverwriteRefusesADirectoryTalusDidNotWrite) {
    const auto dir = test::temp_dir("safety_foreign");
    write(dir / "s.toml", one_ball());
    fs::create_directories(dir / "out");
    write(dir / "out" / "thesis.txt", "three years of work\n");
    EXPECT_EQ(talus_cli("run --no-progress --overwrite " + (dir / "s.toml").string(), dir / "r.log"), 2);
    const std::string log = test::read_file(dir / "r.log");
    EXPECT_TRUE(contains(log, where("s.toml", one_ball(), "\"out\"", "output.dir:"))) << log;  // where the directory was named
    EXPECT_TRUE(contains(log, "was not written by talus")) << log;
    EXPECT_EQ(test::read_file(dir / "out" / "thesis.txt"), "three years of work\n");
    EXPECT_EQ(snapshot(dir / "out").size(), 1u);  // nothing written either
}

TEST(OutputSafety, OverwriteRefusesTheCurrentDirectoryAndDirectoriesHoldingTheInputs) {
    const auto dir = test::temp_dir("safety_cwd");
    std::string sc = one_ball();
    sc.replace(sc.find("dir = \"out\""), 11, "dir = \".\"");
    write(dir / "s.toml", sc);
    write(dir / "notes.txt", "field notes\n");
    write(dir / io::run_marker, "as if an earlier run had written here\n");  // even marked, it is the user's folder
    const auto before = snapshot(dir);
    test::Process p({"run", "--no-progress", "--overwrite", "s.toml"}, dir.parent_path() / "safety_cwd.log", test::in_directory(dir));
    ASSERT_TRUE(p.wait_for(60));
    EXPECT_EQ(p.exit_code(), 2);
    EXPECT_TRUE(contains(test::read_file(dir.parent_path() / "safety_cwd.log"), "is the current directory"))
        << test::read_file(dir.parent_path() / "safety_cwd.log");
    EXPECT_EQ(snapshot(dir), before);

    // A directory that holds the scenario (in a subfolder) or a raster it reads.
    const auto proj = test::temp_dir("safety_inputs");
    fs::create_directories(proj / "model");
    write(proj / "model" / "s.toml", one_ball());
    write(proj / io::run_marker, "\n");
    EXPECT_EQ(
        talus_cli("run --no-progress --overwrite --out " + proj.string() + " " + (proj / "model" / "s.toml").string(), proj.parent_path() / "si.log"),
        2);
    EXPECT_TRUE(contains(test::read_file(proj.parent_path() / "si.log"), "an input of this run")) << test::read_file(proj.parent_path() / "si.log");
    EXPECT_TRUE(fs::exists(proj / "model" / "s.toml"));
}

TEST(OutputSafety, OverwriteNeverReplacesHomeRootOrAnAncestorOfTheCurrentDirectory) {
    // Through the check itself: a test that ran these through the program and failed would
    // remove what it names.
    const Diagnostic where{"s.toml", 3, 7, "output.dir", ""};
    auto refusal = [&](const fs::path& d) {
        try {
            io::RunDirectory::check_new_run(d, true, {}, where);
        } catch (const InputError& e) { return std::string(e.what()); }
        return std::string();
    };
    EXPECT_TRUE(contains(refusal("/"), "is the root directory")) << refusal("/");
    const auto home = test::temp_dir("safety_home");
    write(home / io::run_marker, "\n");
    write(home / ".bashrc", "\n");
    const char* saved = std::getenv("HOME");
    const std::string saved_home = saved ? saved : "";
    setenv("HOME", home.c_str(), 1);
    // From "/": a build directory under the temporary folder (as /tmp/build) would otherwise be
    // refused first as containing the current directory.
    const auto saved_cwd = fs::current_path();
    fs::current_path("/");
    EXPECT_TRUE(contains(refusal(home), "is the home directory")) << refusal(home);
    EXPECT_TRUE(contains(refusal(home.parent_path()), "contains the home directory")) << refusal(home.parent_path());
    fs::current_path(saved_cwd);
    if (saved)
        setenv("HOME", saved_home.c_str(), 1);
    else
        unsetenv("HOME");
    EXPECT_TRUE(contains(refusal(fs::current_path().parent_path()), "contains the current directory")) << refusal(fs::current_path().parent_path());
    EXPECT_TRUE(fs::exists(home / ".bashrc"));
}

TEST(OutputSafety, OverwriteReplacesARunDirectoryTalusWrote) {
    const auto dir = test::temp_dir("safety_replace");
    write(dir / "s.toml", one_ball());
    ASSERT_EQ(talus_cli("run --no-progress " + (dir / "s.toml").string(), dir / "r1.log"), 0) << test::read_file(dir / "r1.log");
    EXPECT_TRUE(fs::exists(dir / "out" / io::run_marker));
    EXPECT_TRUE(contains(test::read_file(dir / "out" / io::run_marker), "pid "));
    write(dir / "out" / "stale.csv", "left from before\n");
    ASSERT_EQ(talus_cli("run --no-progress --overwrite " + (dir / "s.toml").string(), dir / "r2.log"), 0) << test::read_file(dir / "r2.log");
    EXPECT_FALSE(fs::exists(dir / "out" / "stale.csv"));
    EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
}

TEST(OutputSafety, ErrorsInTheBuiltModelComeBeforeAnythingIsWrittenOrRemoved) {
    const auto dir = test::temp_dir("safety_late");
    write(dir / "s.toml", one_ball());
    ASSERT_EQ(talus_cli("run --no-progress " + (dir / "s.toml").string(), dir / "r1.log"), 0) << test::read_file(dir / "r1.log");
    const auto results = snapshot(dir / "out");
    // A monitor on a particle that does not exist.
    std::string bad = one_ball();
    bad.replace(bad.find("target = { id = 0 }"), 19, "target = { id = 999999 }");
    write(dir / "bad.toml", bad);
    EXPECT_EQ(talus_cli("run --no-progress --overwrite --out " + (dir / "out").string() + " " + (dir / "bad.toml").string(), dir / "r2.log"), 2);
    const std::string log = test::read_file(dir / "r2.log");
    EXPECT_TRUE(contains(log, where("bad.toml", bad, "999999", "monitor[0].target.id: 999999 is not a particle id; the scene has particles 0..0")))
        << log;
    EXPECT_EQ(snapshot(dir / "out"), results);  // the old results, untouched
    EXPECT_EQ(talus_cli("check " + (dir / "bad.toml").string(), dir / "c.log"), 2);
    EXPECT_TRUE(contains(test::read_file(dir / "c.log"), where("bad.toml", bad, "999999", "monitor[0].target.id"))) << test::read_file(dir / "c.log");

    // A group with no particle to monitor (the wall's), and a zone whose region holds none.
    std::string wall_group = one_ball();
    wall_group.replace(wall_group.find("target = { id = 0 }"), 19, "target = { group = \"floor\" }");
    write(dir / "wall.toml", wall_group);
    EXPECT_EQ(talus_cli("check " + (dir / "wall.toml").string(), dir / "w.log"), 2);
    EXPECT_TRUE(contains(test::read_file(dir / "w.log"),
                         where("wall.toml", wall_group, "\"floor\" }", "monitor[0].target.group: group \"floor\" has no particle to monitor")))
        << test::read_file(dir / "w.log");
    const std::string zone = many_balls("[[zone]]\ngroup = \"toe\"\nregion = { kind = \"box\", min = [10, 10, 10], max = [11, 11, 11] }\n");
    write(dir / "zone.toml", zone);
    EXPECT_EQ(talus_cli("check " + (dir / "zone.toml").string(), dir / "z.log"), 2);
    EXPECT_TRUE(contains(test::read_file(dir / "z.log"),
                         where("zone.toml", zone, "{ kind = \"box\", min = [10", "zone[0].region: no particle has its centre in this region")))
        << test::read_file(dir / "z.log");
}

TEST(OutputSafety, ASecondRunIntoALockedDirectoryIsRefusedNamingTheHolder) {
    const auto dir = test::temp_dir("safety_lock");
    write(dir / "s.toml", one_ball("1000 s"));
    test::Process first({"run", "--no-progress", (dir / "s.toml").string()}, dir / "first.log");
    for (int k = 0; k < 500 && !fs::exists(dir / "out" / "history.csv"); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(fs::exists(dir / "out" / "history.csv")) << test::read_file(dir / "first.log");
    EXPECT_EQ(talus_cli("run --no-progress --overwrite " + (dir / "s.toml").string(), dir / "second.log"), 2);
    const std::string second = test::read_file(dir / "second.log");
    EXPECT_TRUE(contains(second, fmt::format("is in use by talus process {}", first.pid()))) << second;
    EXPECT_EQ(talus_cli("run --no-progress --resume " + (dir / "out").string(), dir / "resume.log"), 2);
    EXPECT_TRUE(contains(test::read_file(dir / "resume.log"), "is in use by talus process")) << test::read_file(dir / "resume.log");
    EXPECT_FALSE(first.wait_for(0.2)) << "the first run was stopped: " << test::read_file(dir / "first.log");
    EXPECT_TRUE(fs::exists(dir / "out" / "history.csv"));
    // The kernel releases the lock of a process that dies, however it dies.
    first.signal(SIGKILL);
    ASSERT_TRUE(first.wait_for(10));
    write(dir / "s.toml", one_ball());
    EXPECT_EQ(talus_cli("run --no-progress --overwrite " + (dir / "s.toml").string(), dir / "third.log"), 0) << test::read_file(dir / "third.log");
}

namespace {

/// Checks what a run stopped by a failed write left in `out`: no temporary and no empty file,
/// and `latest` naming a whole checkpoint, which resumes (in a copy with room) to the end; or,
/// where the first checkpoint could not be written, no checkpoint at all.
void expect_whole_results(const fs::path& out, const fs::path& scratch, bool checkpoint) {
    for (const auto& e : fs::recursive_directory_iterator(out)) {
        if (!e.is_regular_file()) continue;
        EXPECT_NE(e.path().extension(), ".tmp") << e.path();
        if (e.path().filename() != io::run_marker) { EXPECT_GT(fs::file_size(e.path()), 0u) << e.path(); }
    }
    if (!checkpoint) {
        EXPECT_FALSE(fs::exists(out / "checkpoints" / "latest"));
        return;
    }
    ASSERT_TRUE(fs::exists(out / "checkpoints" / "latest"));
    const std::string name = test::read_file(out / "checkpoints" / "latest");
    ASSERT_TRUE(fs::exists(out / "checkpoints" / name.substr(0, name.find('\n')))) << name;
    const fs::path copy = scratch / "copy";
    fs::remove_all(copy);
    fs::copy(out, copy, fs::copy_options::recursive);
    EXPECT_EQ(talus_cli("run --no-progress --resume " + copy.string(), scratch / "resume.log"), 0) << test::read_file(scratch / "resume.log");
    EXPECT_EQ(test::read_json(copy / "summary.json")["stopped_by"], "duration");
}

}  // namespace

TEST(OutputSafety, AFullDiskStopsTheRunNamingTheFileAndKeepsTheLastCheckpoint) {
    const auto dir = test::temp_dir("safety_full");
    const fs::path disk = dir / "disk";
    fs::create_directories(disk);
    // A small filesystem of its own (CI runs as root); where mounting is not allowed the write
    // limit test below covers the same path.
    // 6 MB: the first frames and two checkpoints fit, the third checkpoint does not.
    if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=6m") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << std::strerror(errno);
    struct Unmount {
        fs::path d;
        ~Unmount() { ::umount2(d.c_str(), MNT_DETACH); }
    } unmount{disk};
    write(dir / "s.toml", many_balls());
    const int rc = talus_cli("run --no-progress --out " + (disk / "out").string() + " " + (dir / "s.toml").string(), dir / "r.log");
    const std::string log = test::read_file(dir / "r.log");
    EXPECT_EQ(rc, 4) << log;
    EXPECT_TRUE(contains(log, "error: cannot write " + (disk / "out").string())) << log;
    EXPECT_TRUE(contains(log, "No space left on device")) << log;
    EXPECT_TRUE(contains(log, "Its last whole checkpoint is checkpoints/checkpoint_")) << log;
    EXPECT_TRUE(contains(log, "talus run --resume " + (disk / "out").string())) << log;
    expect_whole_results(disk / "out", dir, true);
}

TEST(OutputSafety, AWriteThatFailsStopsTheRunWithExitCodeFour) {
    // A file-size limit makes writes past 400 kB fail (EFBIG), as a quota would: no root needed.
    // Frames fit; the first checkpoint (1.8 MB) does not, and is not left behind in part.
    const auto dir = test::temp_dir("safety_fsize");
    write(dir / "s.toml", many_balls());
    test::Process p({"run", "--no-progress", (dir / "s.toml").string()}, dir / "r.log", test::file_size_limit(400'000));
    ASSERT_TRUE(p.wait_for(300));
    const std::string log = test::read_file(dir / "r.log");
    EXPECT_EQ(p.exit_code(), 4) << log;
    EXPECT_TRUE(contains(log, "error: cannot write " + (dir / "out" / "checkpoints" / "checkpoint_").string())) << log;
    EXPECT_TRUE(contains(log, "File too large")) << log;
    EXPECT_TRUE(contains(log, "It has no checkpoint to continue from")) << log;
    expect_whole_results(dir / "out", dir, false);
}

TEST(Checkpoints, DamagedCheckpointsAreLocatedInputErrors) {
    const auto dir = test::temp_dir("ckpt_damaged");
    write(dir / "s.toml", one_ball());
    ASSERT_EQ(talus_cli("run --no-progress --stop-at 0.03 " + (dir / "s.toml").string(), dir / "r.log"), 0) << test::read_file(dir / "r.log");
    std::string name = test::read_file(dir / "out" / "checkpoints" / "latest");
    name = name.substr(0, name.find('\n'));
    const std::string whole = test::read_file(dir / "out" / "checkpoints" / name);
    ASSERT_GT(whole.size(), 100u);
    auto damaged = [&](const std::string& label, const std::string& bytes) {
        const fs::path copy = dir / label;
        fs::remove_all(copy);
        fs::copy(dir / "out", copy, fs::copy_options::recursive);
        std::ofstream(copy / "checkpoints" / name, std::ios::binary | std::ios::trunc) << bytes;
        const int rc = talus_cli("run --no-progress --resume " + copy.string(), dir / (label + ".log"));
        const std::string log = test::read_file(dir / (label + ".log"));
        EXPECT_EQ(rc, 2) << label << ": " << log;
        EXPECT_TRUE(contains(log, "error: " + (copy / "checkpoints" / name).string() + ": ")) << label << ": " << log;
        return log;
    };
    EXPECT_TRUE(contains(damaged("truncated", whole.substr(0, whole.size() / 2)), "truncated or corrupt"));
    std::string flipped = whole;
    flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x10);
    EXPECT_TRUE(contains(damaged("flipped", flipped), "its checksum does not match"));
    EXPECT_TRUE(contains(damaged("empty", ""), "the checkpoint is empty"));
    EXPECT_TRUE(contains(damaged("foreign", "not a checkpoint at all, just text"), "not a talus checkpoint"));
    // `latest` naming a file that is gone.
    fs::remove(dir / "out" / "checkpoints" / name);
    EXPECT_EQ(talus_cli("run --no-progress --resume " + (dir / "out").string(), dir / "gone.log"), 2);
    EXPECT_TRUE(contains(test::read_file(dir / "gone.log"), "does not exist")) << test::read_file(dir / "gone.log");
}

TEST(Checkpoints, ResumeRefusesAnInputFileThatChanged) {
    const auto dir = test::temp_dir("ckpt_inputs");
    terrain::Raster r;
    r.cols = r.rows = 4;
    r.x0 = -2;
    r.y0 = 2;
    r.dx = 1;
    r.dy = -1;
    r.values.assign(16, 0.0);
    terrain::write_geotiff(dir / "ground.tif", r);
    std::string sc = one_ball();
    sc.replace(sc.find("[[wall]]"), sc.find("[[particle]]") - sc.find("[[wall]]"), "[terrain]\nfile = \"ground.tif\"\nmaterial = \"rock\"\n");
    write(dir / "s.toml", sc);
    ASSERT_EQ(talus_cli("run --no-progress --stop-at 0.02 " + (dir / "s.toml").string(), dir / "r1.log"), 0) << test::read_file(dir / "r1.log");
    const terrain::Raster original = r;
    r.values[5] = 0.01;  // one cell raised by a centimetre
    terrain::write_geotiff(dir / "ground.tif", r);
    EXPECT_EQ(talus_cli("run --no-progress --resume " + (dir / "out").string(), dir / "r2.log"), 2);
    EXPECT_TRUE(contains(test::read_file(dir / "r2.log"), (dir / "ground.tif").string() + ": changed since the checkpoint was written"))
        << test::read_file(dir / "r2.log");
    terrain::write_geotiff(dir / "ground.tif", original);
    // What a process killed in the middle of a write leaves: temporaries, which the resume clears.
    write(dir / "out" / "frame_00002.vtp.tmp", "half a fr");
    write(dir / "out" / "checkpoints" / "checkpoint_000000000099.bin.tmp", "half a checkpoint");
    EXPECT_EQ(talus_cli("run --no-progress --resume " + (dir / "out").string(), dir / "r3.log"), 0) << test::read_file(dir / "r3.log");
    EXPECT_FALSE(fs::exists(dir / "out" / "frame_00002.vtp.tmp"));
    EXPECT_FALSE(fs::exists(dir / "out" / "checkpoints" / "checkpoint_000000000099.bin.tmp"));
}

TEST(OutputSafety, AStreamedFileIsWholeOrAbsent) {
    // AtomicFile (frames): pieces through stream() and append() in order, renamed over the old
    // file at commit(); never committed, nothing is left; a write that fails (EFBIG under a
    // file-size limit, as a quota) throws at commit() naming the file, keeps the old version
    // and leaves no temporary.
    const auto dir = test::temp_dir("atomic_file");
    const fs::path file = dir / "frame.vtp", tmp = dir / "frame.vtp.tmp";
    {
        AtomicFile f(file);
        f.stream() << "head ";
        f.append("middle ");
        f.stream() << std::string(200'000, 'x') << " tail";
        f.commit();
    }
    const std::string whole = test::read_file(file);
    EXPECT_EQ(whole.substr(0, 12), "head middle ");
    EXPECT_EQ(whole.size(), 12u + 200'000u + 5u);
    EXPECT_FALSE(fs::exists(tmp));
    {
        AtomicFile f(dir / "abandoned.vtp");
        f.stream() << "never committed";
    }
    EXPECT_FALSE(fs::exists(dir / "abandoned.vtp"));
    EXPECT_FALSE(fs::exists(dir / "abandoned.vtp.tmp"));
    // Writes beyond 1 MB fail with EFBIG (SIGXFSZ ignored so that the write returns the error).
    rlimit old{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 1'000'000;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    std::string message;
    try {
        AtomicFile f(file);
        f.stream() << std::string(3'000'000, 'y');
        f.commit();
    } catch (const OutputError& e) {
        message = e.what();
    }
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("File too large"), std::string::npos) << message;
    EXPECT_EQ(test::read_file(file), whole);
    EXPECT_FALSE(fs::exists(tmp));
    EXPECT_THROW(AtomicFile(dir / "no_such_dir" / "f.vtp"), OutputError);
}
