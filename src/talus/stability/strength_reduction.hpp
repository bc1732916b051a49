#pragma once
// Factor of safety by strength reduction (the DEM form of Dawson et al. 1999): every chosen
// strength is divided by a trial factor F, the model is cycled, and F is bisected between the
// largest factor that still reaches equilibrium and the smallest that fails.
#include "talus/core/json.hpp"
#include <string>
#include <vector>

#include "talus/scenario/scenario.hpp"

namespace talus::stability {

struct ReductionOptions {
    double factor_min = 0.5, factor_max = 4;  // the search interval for F
    double tolerance = 0.01;                  // bisect until the bracket is narrower than this
    double trial_time = 0;                    // simulated time a trial may take [s]; 0 = 10 x the slowest fall
    double ratio_below = 1e-4;                // equilibrium: unbalanced force ratio below this ...
    double max_displacement = 0;              // ... with every free particle within this of where the trial began [m]; 0 = its mean diameter
    bool friction = true, bonds = true, anchors = false;  // which strengths are divided by F
    int threads = 0;
};

struct ReductionTrial {
    double factor = 0;
    bool stable = false;
    std::string reason;  // "equilibrium", "displacement", "time"
    double time = 0;     // simulated time the trial took [s]
    double max_displacement = 0;
    double unbalanced_ratio = 0;
};

struct ReductionResult {
    double factor_of_safety = 0;  // midpoint of [stable, failed]
    double stable_factor = 0, failed_factor = 0;
    bool bracketed = false;   // false: the answer is below factor_min or above factor_max
    double initial_time = 0;  // settling at F = 1 before the trials [s]
    std::vector<ReductionTrial> trials;
};

/// The scaling a trial factor F applies (1/F on the chosen strengths; friction as tan(phi)/F).
scenario::StrengthScaling reduction_scaling(double factor, const ReductionOptions& options);

ReductionResult strength_reduction(const scenario::Scenario& sc, const ReductionOptions& options);

/// `talus srm --json`: the factor, its bracket and every trial.
Json to_json(const ReductionResult& result);

}  // namespace talus::stability
