#!/usr/bin/env python3
"""Writes the synthetic Cidu-like dip slope of this example (numpy only), next to this script:

  pre_event.asc        a slope parallel to bedding dipping 15 deg toward +x (east), cut at its
                       toe by a 12 m road cut at 60 deg, the road, an embankment down to the
                       valley floor and an opposite slope rising at 30 deg;
  sliding_surface.asc  the same terrain with the source slab removed: inside the source
                       rectangle the bedding plane 9 m below the surface, down to where it
                       daylights in the road cut (the cut is deeper than the slab);
  source.geojson       the source rectangle (map view), the body's polygon.

Grid: 4 m cells, x 0 .. 480 m, y 0 .. 160 m (a local metric grid, no projection)."""
import json
import math
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CELL = 4.0
NX, NY = 120, 40
DIP = math.radians(15)
SLAB = 9.0                   # m, the slab above the bedding plane
TOP = 200.0                  # m, elevation at x = 0
CUT_TOP, CUT_HEIGHT, CUT_ANGLE = 300.0, 12.0, math.radians(60)
ROAD_WIDTH = 15.0
VALLEY_FLOOR, VALLEY_START, VALLEY_END = 95.0, 360.0, 390.0
OPPOSITE = math.radians(30)
# The bedding SLAB below the surface daylights in the cut face where the two meet.
DAYLIGHT = CUT_TOP + SLAB / (math.tan(CUT_ANGLE) - math.tan(DIP))
SOURCE = (240.0, 65.0, DAYLIGHT, 95.0)  # xmin, ymin, xmax, ymax


def surface(x):
    z_slope = TOP - math.tan(DIP) * x
    if x <= CUT_TOP:
        return z_slope
    z_cut_top = TOP - math.tan(DIP) * CUT_TOP
    z_road = z_cut_top - CUT_HEIGHT
    cut_end = CUT_TOP + CUT_HEIGHT / math.tan(CUT_ANGLE)
    if x <= cut_end:
        return z_cut_top - math.tan(CUT_ANGLE) * (x - CUT_TOP)
    road_end = cut_end + ROAD_WIDTH
    if x <= road_end:
        return z_road
    if x <= VALLEY_START:  # the road's embankment down to the valley floor
        return z_road + (VALLEY_FLOOR - z_road) * (x - road_end) / (VALLEY_START - road_end)
    if x <= VALLEY_END:
        return VALLEY_FLOOR
    return VALLEY_FLOOR + math.tan(OPPOSITE) * (x - VALLEY_END)


def write_asc(path, z):
    with open(path, "w") as f:
        f.write(f"ncols {NX}\nnrows {NY}\nxllcorner 0.0\nyllcorner 0.0\ncellsize {CELL}\nNODATA_value -9999\n")
        for row in z:
            f.write(" ".join(f"{v:.3f}" for v in row) + "\n")


x = (np.arange(NX) + 0.5) * CELL
y = (NY - np.arange(NY) - 0.5) * CELL  # row 0 is the northern row
pre = np.array([[surface(xi) for xi in x] for _ in y])
inside = (x[None, :] >= SOURCE[0] - CELL) & (x[None, :] <= SOURCE[2] + CELL) & (y[:, None] >= SOURCE[1] - CELL) & (y[:, None] <= SOURCE[3] + CELL)
bedding = TOP - math.tan(DIP) * x[None, :] - SLAB
sliding = np.where(inside, np.minimum(pre, bedding), pre)
write_asc(HERE / "pre_event.asc", pre)
write_asc(HERE / "sliding_surface.asc", sliding)
ring = [[SOURCE[0], SOURCE[1]], [SOURCE[2], SOURCE[1]], [SOURCE[2], SOURCE[3]], [SOURCE[0], SOURCE[3]], [SOURCE[0], SOURCE[1]]]
with open(HERE / "source.geojson", "w") as f:
    json.dump({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": "source"},
                                                          "geometry": {"type": "Polygon", "coordinates": [ring]}}]}, f)
print(f"wrote pre_event.asc, sliding_surface.asc, source.geojson; the bedding daylights at x = {DAYLIGHT:.1f} m")
