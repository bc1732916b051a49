#!/usr/bin/env python3
"""Writes the synthetic dip slope of this example (numpy only), next to this script:

  pre_event.asc        a slope parallel to bedding dipping 15 deg toward +x (east), cut at its
                       toe by a 25 m road cut at 60 deg, a road bench, a valley floor and an
                       opposite slope rising at 25 deg;
  sliding_surface.asc  the same terrain with the source slab removed: inside the source
                       rectangle the bedding plane 20 m below the slope's surface, down to
                       where it daylights in the road cut (the cut is deeper than the slab);
  source.geojson       the source rectangle (map view), the body's polygon.

Grid: 5 m cells, x 0 .. 1200 m, y 0 .. 400 m (a local metric grid, no projection)."""
import json
import math
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CELL = 5.0
NX, NY = 240, 80
DIP = math.radians(15)
SLAB = 20.0                  # m, the slab's thickness above the bedding plane
CUT_TOP, CUT_HEIGHT, CUT_ANGLE = 700.0, 25.0, math.radians(60)
ROAD_WIDTH = 20.0
VALLEY_FLOOR, VALLEY_START, VALLEY_END = 90.0, 800.0, 850.0
OPPOSITE = math.radians(25)
SOURCE = (500.0, 140.0, 720.0, 260.0)  # xmin, ymin, xmax, ymax: to where the bedding daylights in the cut


def surface(x):
    z_slope = 300.0 - math.tan(DIP) * x
    if x <= CUT_TOP:
        return z_slope
    z_cut_top = 300.0 - math.tan(DIP) * CUT_TOP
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
inside = (x[None, :] >= SOURCE[0]) & (x[None, :] <= SOURCE[2]) & (y[:, None] >= SOURCE[1]) & (y[:, None] <= SOURCE[3])
bedding = 300.0 - math.tan(DIP) * x[None, :] - SLAB
after = np.where(inside, np.minimum(pre, bedding), pre)
write_asc(HERE / "pre_event.asc", pre)
write_asc(HERE / "sliding_surface.asc", after)
x0, y0, x1, y1 = SOURCE
ring = [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
(HERE / "source.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"name": "source"}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
print(f"wrote pre_event.asc, sliding_surface.asc ({NX} x {NY} cells of {CELL} m) and source.geojson; "
      f"slab volume on the grid {np.sum(pre - after) * CELL * CELL:.0f} m3")
