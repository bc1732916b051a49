#!/usr/bin/env python3
"""Writes the synthetic Xinmo-like slope of this example (numpy only), next to this script.

In seed 003's own frame: x east 0 .. 1,480 m, y north 0 .. 2,910 m, z up; the mass travels
south (-y), from a rear edge at 3,460 m down a 47 deg slip surface to a shear outlet at about
3,100 m, then over a colluvium apron on a 30 deg slope, down a path that flattens and bends
east (the seed's pre-existing gully turns the mass), onto a valley floor and against the
opposite slope. The apron lies on 26 deg, below its 29 deg friction: on this smooth bedrock
an apron on 30 deg slid off on its own at the release, before the source reached it (the
seed's colluvium is "in critical stable" on its real, rough bed).

  bedrock.asc      the sliding bed: the slip surface under the source, the bedrock under the
                   colluvium, the path (the post-event surface of seed 003, Fig. 5)
  pre_event.asc    the bedrock with the source (up to 75 m thick) and the colluvium apron (up
                   to 53 m) on it
  rigid_bed.asc    the rigid-bed case's terrain: the bedrock with the apron as rock (its top
                   surface), the source area as in bedrock.asc
  source.geojson   the source's outline (map view), the block body's polygon
  apron.geojson    the colluvium apron's outline

Grid: 10 m cells (148 x 291), a local metric grid (no projection). Prints the two bodies'
volumes (midpoint rule on the cells)."""
import json
import math
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CELL = 10.0
NX, NY = 148, 291

REAR_Y, REAR_Z = 2700.0, 3460.0  # the source's rear edge
SLIP = math.radians(47)
OUTLET_Y = REAR_Y - (REAR_Z - 3100.0) / math.tan(SLIP)  # the shear outlet at 3,100 m: y = 2,364 m
# The path below the outlet, south: (y where the stretch ends, its slope).
PATH = [(1900.0, math.radians(26)), (1000.0, math.radians(20)), (350.0, math.radians(10)), (150.0, math.radians(2))]
OPPOSITE = math.radians(25)  # the opposite slope, south of the valley floor
RIDGE = math.radians(20)     # behind the rear edge

SOURCE = (325.0, OUTLET_Y, 775.0, REAR_Y)  # xmin, ymin, xmax, ymax
SOURCE_THICKNESS = 75.0
APRON = (325.0, 1950.0, 775.0, 2330.0)
APRON_THICKNESS = 53.0


def profile(y):
    """The bedrock along the gully's axis."""
    if y >= REAR_Y:
        return REAR_Z + (y - REAR_Y) * math.tan(RIDGE)
    if y >= OUTLET_Y:
        return REAR_Z - (REAR_Y - y) * math.tan(SLIP)
    z, top = 3100.0, OUTLET_Y
    for end, slope in PATH:
        if y >= end:
            return z - (top - y) * math.tan(slope)
        z -= (top - end) * math.tan(slope)
        top = end
    return z + (top - y) * math.tan(OPPOSITE)


def axis(y):
    """The gully's axis: x = 550 m down to the apron's foot, bending east to 850 m by y = 500 m."""
    if y >= 1900.0:
        return 550.0
    if y <= 500.0:
        return 850.0
    return 550.0 + 300.0 * (1900.0 - y) / 1400.0


def lens(x, y, box, thickness):
    """A lens over a rectangle: thickness x sin(pi u) sin(pi v), zero outside."""
    u = (x - box[0]) / (box[2] - box[0])
    v = (y - box[1]) / (box[3] - box[1])
    inside = (u > 0) & (u < 1) & (v > 0) & (v < 1)
    return np.where(inside, thickness * np.sin(math.pi * np.clip(u, 0, 1)) * np.sin(math.pi * np.clip(v, 0, 1)), 0.0)


def write_asc(path, z):
    with open(path, "w") as f:
        f.write(f"ncols {NX}\nnrows {NY}\nxllcorner 0.0\nyllcorner 0.0\ncellsize {CELL}\nNODATA_value -9999\n")
        for row in z:
            f.write(" ".join(f"{v:.2f}" for v in row) + "\n")


def write_polygon(path, box, name):
    ring = [[box[0], box[1]], [box[2], box[1]], [box[2], box[3]], [box[0], box[3]], [box[0], box[1]]]
    feature = {"type": "Feature", "properties": {"name": name}, "geometry": {"type": "Polygon", "coordinates": [ring]}}
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}, indent=1) + "\n")


x = (np.arange(NX) + 0.5) * CELL
y = (NY - np.arange(NY) - 0.5) * CELL  # row 0 is the northern row
X, Y = np.meshgrid(x, y)
bedrock = np.vectorize(profile)(Y) + 2.5e-4 * (X - np.vectorize(axis)(Y)) ** 2  # a gully 60 m deep 500 m off its axis
source = lens(X, Y, SOURCE, SOURCE_THICKNESS)
apron = lens(X, Y, APRON, APRON_THICKNESS)
write_asc(HERE / "bedrock.asc", bedrock)
write_asc(HERE / "pre_event.asc", bedrock + source + apron)
write_asc(HERE / "rigid_bed.asc", bedrock + apron)
write_polygon(HERE / "source.geojson", SOURCE, "source")
write_polygon(HERE / "apron.geojson", APRON, "colluvium")
print(f"source {source.sum() * CELL * CELL / 1e6:.2f} million m3, colluvium apron {apron.sum() * CELL * CELL / 1e6:.2f} million m3 (bulk)")
print(f"rear edge z = {REAR_Z:.0f} m at y = {REAR_Y:.0f} m, shear outlet z = 3100 m at y = {OUTLET_Y:.0f} m")
