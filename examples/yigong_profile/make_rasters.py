#!/usr/bin/env python3
"""Writes the synthetic Yigong-like profile of this example (numpy only), next to this script.

The profile follows the shape the seed describes (seed 001, section 4.1): a steep source whose
crown is at 5000 m, a basal entrainment zone below it, a long channel and the Yigong valley
2900 m lower and about 10 km away, with the opposite bank rising 1500 m beyond it.

  bed.asc            the sliding bed and the ground (the terrain wall);
  source_top.asc     the top of the source: the bed plus a lens up to 300 m thick on the
                     steep slope (elsewhere equal to the bed: no thickness);
  erodible_top.asc   the top of the erodible layer: the bed plus 80 m over the entrainment zone.

Grid: 20 m cells along x (0 .. 14 km), three rows across (centres y = -20, 0, 20 m; a 2D run reads the
row through y = 0). A local metric grid, no projection."""
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CELL = 20.0
NX, NY = 700, 3
# The bed: (x, z) corners, linear in between.
BED = [(0, 5250), (600, 5000), (3200, 3300), (5500, 2950), (10500, 2150), (11500, 2100), (12500, 2500), (14000, 3600)]
SOURCE = (700.0, 3000.0, 300.0)       # from, to [m], largest thickness [m]: a sine lens
ERODIBLE = (3300.0, 5400.0, 80.0, 150.0)  # from, to, thickness, length of the tapered ends [m]


def bed(x):
    xs, zs = zip(*BED)
    return np.interp(x, xs, zs)


def source_thickness(x):
    a, b, t = SOURCE
    inside = (x > a) & (x < b)
    return np.where(inside, t * np.sin(np.pi * np.clip((x - a) / (b - a), 0, 1)), 0.0)


def erodible_thickness(x):
    a, b, t, taper = ERODIBLE
    ramp = np.clip(np.minimum(x - a, b - x) / taper, 0, 1)
    return t * ramp


def write_asc(path, z):
    with open(path, "w") as f:
        f.write(f"ncols {NX}\nnrows {NY}\nxllcorner 0.0\nyllcorner -30.0\ncellsize {CELL}\nNODATA_value -9999\n")
        for _ in range(NY):
            f.write(" ".join(f"{v:.3f}" for v in z) + "\n")


x = (np.arange(NX) + 0.5) * CELL
z_bed = bed(x)
write_asc(HERE / "bed.asc", z_bed)
write_asc(HERE / "source_top.asc", z_bed + source_thickness(x))
write_asc(HERE / "erodible_top.asc", z_bed + erodible_thickness(x))
print(f"bed from {z_bed.max():.0f} m to {z_bed.min():.0f} m; source {np.trapz(source_thickness(x), x):.3g} m2, "
      f"erodible layer {np.trapz(erodible_thickness(x), x):.3g} m2 (per m of width)")
