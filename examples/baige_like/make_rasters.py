#!/usr/bin/env python3
"""Writes the synthetic Baige-like site of this example (numpy only), next to this script:

  bed.asc     the sliding surface and the ground around it (the terrain of the run): a plateau at
              3750 m, a slope of 24 deg falling 850 m to a river valley at 2900 m (150 m wide,
              running north-south, across the slide's path), and the opposite bank rising at
              30 deg. The slope is a shallow trough across its width (40 m deeper in its axis
              than 800 m to either side, flat beyond), as a scar is;
  top.asc     the ground before the slide: the bed plus the source body, a lens 1,500 m long
              (x) and 600 m wide (y) with its thickest point (67.9 m) at its centre, whose volume
              is 24 million m3 (the seed's Baige landslide: 24 Mm3, 850 m of drop, the river and
              the opposite slope it dammed and ran up).

Grid: 10 m cells (the seed's DEM spacing), x 0 .. 3600 m (flow toward +x, east), y 0 .. 2800 m
(1,400 m of valley on either side of the slide's axis, for the debris that runs along the river),
a local metric grid without projection."""
import math
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CELL = 10.0
NX, NY = 360, 280
PLATEAU_Z, CREST_X = 3750.0, 200.0
SLOPE = math.radians(24)
RIVER_Z = 2900.0
TOE_X = CREST_X + (PLATEAU_Z - RIVER_Z) / math.tan(SLOPE)  # 2109 m: where the slope meets the river
RIVER_WIDTH = 150.0
OPPOSITE = math.radians(30)
TROUGH_DEPTH, AXIS_Y, HALF_WIDTH = 40.0, 1400.0, 800.0
# The source lens: centre, semi-axes and the peak thickness that makes 24 Mm3 ((pi/2) a b t).
CX, CY, A, B = 950.0, 1400.0, 750.0, 300.0
VOLUME = 24.0e6
T_MAX = VOLUME / (0.5 * math.pi * A * B)


def profile(x):
    """The bed along the slide's axis (no trough)."""
    if x <= CREST_X:
        return PLATEAU_Z
    if x <= TOE_X:
        return PLATEAU_Z - math.tan(SLOPE) * (x - CREST_X)
    if x <= TOE_X + RIVER_WIDTH:
        return RIVER_Z
    return RIVER_Z + math.tan(OPPOSITE) * (x - TOE_X - RIVER_WIDTH)


def trough(x, y):
    """How much higher the slope's sides are than its axis: full on the slope, fading out over
    the last 200 m above the river (the valley floor is flat across)."""
    fade = min(1.0, max(0.0, (TOE_X - x) / 200.0))
    return TROUGH_DEPTH * min(1.0, ((y - AXIS_Y) / HALF_WIDTH) ** 2) * fade


def write_asc(path, z):
    with open(path, "w") as f:
        f.write(f"ncols {NX}\nnrows {NY}\nxllcorner 0.0\nyllcorner 0.0\ncellsize {CELL}\nNODATA_value -9999\n")
        for row in z:
            f.write(" ".join(f"{v:.3f}" for v in row) + "\n")


if __name__ == "__main__":
    x = (np.arange(NX) + 0.5) * CELL
    y = (NY - np.arange(NY) - 0.5) * CELL  # row 0 is the northern row
    bed = np.array([[profile(xi) + trough(xi, yi) for xi in x] for yi in y])
    r2 = ((x[None, :] - CX) / A) ** 2 + ((y[:, None] - CY) / B) ** 2
    thickness = np.where(r2 < 1, T_MAX * (1 - r2), 0.0)
    write_asc(HERE / "bed.asc", bed)
    write_asc(HERE / "top.asc", bed + thickness)
    print(f"wrote bed.asc and top.asc ({NX} x {NY} cells of {CELL:g} m); source volume on the grid "
          f"{thickness.sum() * CELL * CELL / 1e6:.2f} Mm3 (lens {VOLUME / 1e6:g} Mm3, peak {T_MAX:.1f} m); "
          f"slope toe at x = {TOE_X:.0f} m, river {RIVER_Z:g} m")
