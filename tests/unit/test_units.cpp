#include <gtest/gtest.h>

#include <numbers>

#include "talus/core/units.hpp"

using namespace talus;

TEST(Units, ConvertsToSI) {
    EXPECT_DOUBLE_EQ(*parse_quantity("26 MPa", Dimension::stress).value, 26e6);
    EXPECT_DOUBLE_EQ(*parse_quantity("2.5 km", Dimension::length).value, 2500);
    EXPECT_DOUBLE_EQ(*parse_quantity("300 s", Dimension::time).value, 300);
    EXPECT_DOUBLE_EQ(*parse_quantity("15 deg", Dimension::angle).value, 15 * std::numbers::pi / 180);
    EXPECT_DOUBLE_EQ(*parse_quantity("2600 kg/m3", Dimension::density).value, 2600);
    EXPECT_DOUBLE_EQ(*parse_quantity("1e8 N/m", Dimension::stiffness).value, 1e8);
    EXPECT_DOUBLE_EQ(*parse_quantity("0.02 m/s", Dimension::velocity).value, 0.02);
    EXPECT_DOUBLE_EQ(*parse_quantity("825.8 1/s", Dimension::rate).value, 825.8);
    EXPECT_DOUBLE_EQ(*parse_quantity("3", Dimension::length).value, 3);
}

TEST(Units, TonneIsMassOrTonneForceByContext) {
    EXPECT_DOUBLE_EQ(*parse_quantity("60 t", Dimension::mass).value, 60e3);
    EXPECT_DOUBLE_EQ(*parse_quantity("60 t", Dimension::force).value, 60e3 * 9.80665);
}

TEST(Units, ErrorsSayWhatWasExpected) {
    const auto wrong_unit = parse_quantity("26 m", Dimension::stress);
    EXPECT_FALSE(wrong_unit.value);
    EXPECT_NE(wrong_unit.error.find("unknown unit \"m\""), std::string::npos);
    EXPECT_NE(wrong_unit.error.find("MPa"), std::string::npos);
    const auto bare_angle = parse_quantity("15", Dimension::angle);
    EXPECT_FALSE(bare_angle.value);
    EXPECT_NE(bare_angle.error.find("no unit"), std::string::npos);
    EXPECT_FALSE(parse_quantity("fast", Dimension::velocity).value);
    EXPECT_FALSE(parse_quantity("1 kg", Dimension::dimensionless).value);
}
