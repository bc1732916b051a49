// Plane attitudes as geologists write them, including the five sets of seed 000 (Cidu).
#include <gtest/gtest.h>

#include <cmath>

#include "talus/geometry/attitude.hpp"

using namespace talus;

namespace {
constexpr double deg = 3.14159265358979323846 / 180;

void expect_attitude(const geometry::AttitudeResult& r, double dip_direction, double dip) {
    ASSERT_TRUE(r.value.has_value()) << r.error;
    EXPECT_NEAR(r.value->dip_direction / deg, dip_direction, 1e-9);
    EXPECT_NEAR(r.value->dip / deg, dip, 1e-9);
}
}  // namespace

TEST(Attitude, QuadrantStrikeDipOfTheCiduJointSets) {
    expect_attitude(geometry::parse_strike_dip("N45E/15E"), 135, 15);    // A-1, the bedding
    expect_attitude(geometry::parse_strike_dip("N44E/45E"), 134, 45);
    expect_attitude(geometry::parse_strike_dip("N67E/60E"), 157, 60);    // B
    expect_attitude(geometry::parse_strike_dip("N55W/55N"), 35, 55);     // C
    expect_attitude(geometry::parse_strike_dip("N26W/50S"), 244, 50);    // D
    expect_attitude(geometry::parse_strike_dip("N45°E/15°E"), 135, 15);  // with degree signs, as printed
    expect_attitude(geometry::parse_strike_dip("s30e / 20w"), 240, 20);  // S30E = 150; W side: 240
}

TEST(Attitude, AzimuthStrikeAndDipDirection) {
    expect_attitude(geometry::parse_strike_dip("045/15SE"), 135, 15);
    expect_attitude(geometry::parse_strike_dip("045/15NW"), 315, 15);
    expect_attitude(geometry::parse_strike_dip("045/15"), 135, 15);  // right-hand rule
    expect_attitude(geometry::parse_strike_dip("350/30"), 80, 30);
    expect_attitude(geometry::parse_dip_direction("135/15"), 135, 15);
    expect_attitude(geometry::parse_dip_direction("0/90"), 0, 90);
}

TEST(Attitude, NormalPointsUpAndTowardTheDip) {
    const auto a = geometry::parse_dip_direction("90/45");
    ASSERT_TRUE(a.value);
    const Vec3 n = geometry::plane_normal(*a.value);  // a plane dipping east: z = -x
    EXPECT_NEAR(n.x, std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(n.y, 0, 1e-12);
    EXPECT_NEAR(n.z, std::sqrt(0.5), 1e-12);
}

TEST(Attitude, ClearErrors) {
    EXPECT_NE(geometry::parse_strike_dip("N95E/15E").error.find("not a quadrant bearing"), std::string::npos);
    EXPECT_NE(geometry::parse_strike_dip("N45E/95E").error.find("not an angle 0-90"), std::string::npos);
    EXPECT_NE(geometry::parse_strike_dip("N45E/15NE").error.find("runs along the strike"), std::string::npos);
    EXPECT_NE(geometry::parse_strike_dip("N45E 15E").error.find("no '/'"), std::string::npos);
    EXPECT_NE(geometry::parse_strike_dip("N45E/15Q").error.find("not a compass direction"), std::string::npos);
    EXPECT_NE(geometry::parse_dip_direction("400/15").error.find("expected dip direction/dip"), std::string::npos);
}
