#pragma once
// Deposit thickness from a particle state, on the terrain's grid, by two methods:
//  - surface: the top of the particles above each cell centre minus the terrain there;
//  - volume:  the particles' solid volume over each cell / (1 - porosity) / cell area.
// A particle wider than a cell is spread over the cells whose centres it covers in map view,
// each by its vertical chord there (the chords integrate to the particle's volume; they are
// scaled so that it is conserved exactly); a smaller one goes to the cell under its centre.
// In 2D (disks of unit thickness in the x-z plane) only the row through y = 0 is filled.
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::terrain {

struct DepositMaps {
    Raster surface;  // [m]
    Raster volume;   // [m]
};

/// In 2D, area is the length of profile thicker than the threshold [m] and volume is per
/// metre of width [m2].
struct DepositFigures {
    double threshold = 0;       // [m]
    double area = 0;            // cells thicker than the threshold [m2]
    double max_thickness = 0;   // [m]
    double mean_thickness = 0;  // over those cells [m]
    double volume = 0;          // sum of thickness x cell area over all cells [m3]
};

/// `bulk`, where given: the volume each particle adds to the volume map [m3] in place of its
/// ball's / (1 - porosity) (a rigid block's share of its own volume: it is solid).
DepositMaps deposit_maps(const Raster& terrain, const std::vector<Vec3>& positions, const std::vector<Real>& radii, double porosity, int dimension,
                         const std::vector<Real>& bulk = {});

DepositFigures deposit_figures(const Raster& thickness, double threshold, int dimension);

}  // namespace talus::terrain
