#include <gtest/gtest.h>

#include <cmath>

#include "talus/dem/damping.hpp"

using namespace talus;
using dem::LinearContact;

// Seed 000 Table 1 (after Giani et al. 2004): restitution -> damping ratio, given to 2 decimals.
TEST(Damping, ReproducesSeedTable1) {
    const double table[][2] = {{0.50, 0.21}, {0.35, 0.32}, {0.30, 0.36}, {0.25, 0.40},  // normal
                               {0.95, 0.02}, {0.85, 0.05}, {0.70, 0.11}};               // shear
    for (const auto& row : table) {
        const double beta = dem::damping_from_restitution(row[0], LinearContact::NormalMode::full);
        EXPECT_NEAR(beta, row[1], 0.006) << "e = " << row[0];  // the table rounds to 0.01
    }
    // The table's last shear row (0.55 -> 0.20) is off the relation by 0.013; we keep the relation.
    EXPECT_NEAR(dem::damping_from_restitution(0.55, LinearContact::NormalMode::full), 0.187, 0.001);
}

TEST(Damping, RoundTripsInBothModes) {
    for (auto mode : {LinearContact::NormalMode::full, LinearContact::NormalMode::no_tension}) {
        for (double e = 0.2; e <= 0.951; e += 0.05) {
            const double beta = dem::damping_from_restitution(e, mode);
            ASSERT_GE(beta, 0);
            EXPECT_NEAR(dem::restitution_from_damping(beta, mode), e, 1e-12);
        }
    }
}

TEST(Damping, NoTensionNeedsMoreDampingForTheSameRestitution) {
    for (double e = 0.2; e <= 0.951; e += 0.05) {
        EXPECT_GT(dem::damping_from_restitution(e, LinearContact::NormalMode::no_tension),
                  dem::damping_from_restitution(e, LinearContact::NormalMode::full));
    }
    EXPECT_LT(dem::damping_from_restitution(0.1, LinearContact::NormalMode::no_tension), 0);  // below exp(-2)
    EXPECT_DOUBLE_EQ(dem::damping_from_restitution(1.0, LinearContact::NormalMode::full), 0);
}
