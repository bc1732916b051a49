#pragma once
// Numerical laboratory tests on a bonded specimen, the way both seeds derived micro-parameters
// from laboratory values: uniaxial compression (UCS, Young's modulus, Poisson's ratio) and
// direct shear under a constant normal stress (peak and residual strength).
//
// The specimen is made like the scenario's body of the chosen group: its material, its fill
// (kind, radii, porosity) in a box, bonded by its [[bond]] table, no gravity, local damping 0.7
// (PFC's for quasi-static tests). Platens and shear-box halves are layers of the specimen's own
// particles moved at a prescribed velocity (bonded, rough platens).
#include "talus/core/json.hpp"
#include <array>
#include <string>
#include <vector>

#include "talus/scenario/scenario.hpp"

namespace talus::calibrate {

struct LabOptions {
    std::string group;                  // the body (and bond table) to test
    double diameters_across = 10;       // specimen width in mean particle diameters (height: 2x for UCS, 1x for shear)
    double strain_per_step = 5e-7;      // axial strain (UCS) or shear displacement / width (shear) per step
    double max_strain = 0.03;           // stop a test there if it has not softened yet
    std::vector<double> normal_stress;  // direct shear normal stresses [Pa]; empty = none
    int threads = 1;
};

struct UcsResult {
    std::size_t particles = 0, bonds = 0;
    double width = 0, height = 0;  // specimen [m]
    double ucs = 0;                // peak axial stress [Pa]
    double peak_strain = 0;
    double young = 0;       // slope of stress-strain between 10 % and 50 % of the peak [Pa]
    double poisson = 0;     // - lateral / axial strain over the same range
    bool softened = false;  // stress fell below 70 % of the peak after it
    long long broken_tension = 0, broken_shear = 0;
    std::vector<std::array<double, 3>> curve;  // axial strain, axial stress [Pa], lateral strain
};

struct ShearResult {
    double normal_stress = 0;                  // [Pa]
    double peak = 0, residual = 0;             // shear stress [Pa]: the largest, and the mean over the last fifth
    double peak_displacement = 0;              // [m]
    std::vector<std::array<double, 3>> curve;  // shear displacement [m], shear stress [Pa], normal displacement [m]
};

UcsResult uniaxial_compression(const scenario::Scenario& sc, const LabOptions& options);
ShearResult direct_shear(const scenario::Scenario& sc, const LabOptions& options, double normal_stress);

/// `talus lab --json`: a test's figures (the curves go to --csv).
Json to_json(const UcsResult& result);
Json to_json(double normal_stress, const ShearResult& result);

}  // namespace talus::calibrate
