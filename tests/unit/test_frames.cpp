// VTK frames: the fields the scenario reference documents, and byte counts that do not wrap.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <regex>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {

const char* two_balls = R"(
[simulation]
duration = "0.01 s"
threads = 1
gravity = [0, 0, 0]
[output]
dir = "out"
fields = ["friction", "normal_stress", "speed"]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.35
[[particle]]
position = [0, 0, 0]
radius = 0.1
material = "rock"
[[particle]]
position = [0.19, 0, 0]
radius = 0.1
material = "rock"
)";

/// The decoded bytes of the DataArray `name` in a .vtp written by talus.
std::string array_bytes(const std::string& vtp, const std::string& name) {
    const std::regex re("Name=\"" + name + "\"[^>]*>\\s*([A-Za-z0-9+/=]+)\\s*</DataArray>");
    std::smatch m;
    if (!std::regex_search(vtp, m, re)) return "";
    return test::base64_decode(m[1].str());
}

}  // namespace

TEST(Frames, FrictionIsAFrameFieldAsDocumented) {
    const auto dir = test::temp_dir("frames_friction");
    std::ofstream(dir / "s.toml") << two_balls;
    ASSERT_EQ(test::run_cli("run --no-progress " + (dir / "s.toml").string(), dir / "r.log"), 0) << test::read_file(dir / "r.log");
    const std::string vtp = test::read_file(dir / "out" / "frame_00000.vtp");
    // Without a friction law each particle's coefficient is its class's constant friction.
    const std::string bytes = array_bytes(vtp, "friction");
    ASSERT_EQ(bytes.size(), 8u + 2 * sizeof(double)) << vtp.substr(0, 400);
    double mu[2];
    std::memcpy(mu, bytes.data() + 8, sizeof mu);
    EXPECT_DOUBLE_EQ(mu[0], 0.35);
    EXPECT_DOUBLE_EQ(mu[1], 0.35);
    // The two overlap by 0.01 m: the mean normal stress k_n x overlap / (4 pi r^2), k_n = 1e6 / 2.
    const std::string stress = array_bytes(vtp, "normal_stress");
    ASSERT_EQ(stress.size(), 8u + 2 * sizeof(double));
    double sigma[2];
    std::memcpy(sigma, stress.data() + 8, sizeof sigma);
    EXPECT_NEAR(sigma[0], 5e5 * 0.01 / (4 * std::acos(-1.0) * 0.01), 1e-6);
}

TEST(Frames, ByteCountsAreSixtyFourBitSoLargeArraysDoNotWrap) {
    const auto dir = test::temp_dir("frames_uint64");
    std::ofstream(dir / "s.toml") << two_balls;
    ASSERT_EQ(test::run_cli("run --no-progress " + (dir / "s.toml").string(), dir / "r.log"), 0) << test::read_file(dir / "r.log");
    for (const char* file : {"frame_00000.vtp", "frame_00001.vtp"}) {
        const std::string vtp = test::read_file(dir / "out" / file);
        EXPECT_NE(vtp.find("header_type=\"UInt64\""), std::string::npos) << file;
        EXPECT_EQ(vtp.find("UInt32"), std::string::npos) << file;
        // Each block starts with its byte count as 8 bytes: positions are 2 x 3 doubles.
        const std::string pos = array_bytes(vtp, "position");
        ASSERT_EQ(pos.size(), 8u + 48u);
        std::uint64_t count = 0;
        std::memcpy(&count, pos.data(), 8);
        EXPECT_EQ(count, 48u);
    }
}
