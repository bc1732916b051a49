#!/usr/bin/env python3
"""Builds the Maunga Whau rock avalanche's source: finds the steepest flank of the volcano and
carves an elliptical slide scar into it (the sliding surface), written next to this script as
sliding_surface.asc. The slide body is the rock between the real surface and that scar.

Run from anywhere: python3 make_source.py (numpy only). The scar's size is set below."""
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
DEM = HERE.parent.parent / "data" / "maunga_whau_10m.asc"
HALF_LENGTH = 70.0   # m, down the slope
HALF_WIDTH = 45.0    # m, across it
MAX_DEPTH = 14.0     # m, at the scar's centre


def read_asc(path):
    header = {}
    with open(path) as f:
        for _ in range(6):
            key, value = f.readline().split()
            header[key.lower()] = float(value)
        z = np.loadtxt(f)
    return header, z


def write_asc(path, header, z):
    with open(path, "w") as f:
        for key in ("ncols", "nrows", "xllcorner", "yllcorner", "cellsize", "nodata_value"):
            value = header[key]
            f.write(f"{key} {int(value) if key in ('ncols', 'nrows') else value}\n")
        for row in z:
            f.write(" ".join(f"{v:.3f}" for v in row) + "\n")


header, z = read_asc(DEM)
cell = header["cellsize"]
rows, cols = z.shape
# Cell centres: row 0 is the northern row.
x = header["xllcorner"] + (np.arange(cols) + 0.5) * cell
y = header["yllcorner"] + (rows - np.arange(rows) - 0.5) * cell
X, Y = np.meshgrid(x, y)
gy, gx = np.gradient(z, -cell, cell)  # dz/dy (y grows northward = up the rows), dz/dx
slope = np.degrees(np.arctan(np.hypot(gx, gy)))
# The steepest outer flank: the largest slope averaged over 5 x 5 cells, among the places with
# RUNOUT_ROOM metres of grid downslope along which the ground keeps falling (not into the crater).
RUNOUT_ROOM = 250.0


def ground(px, py):
    c = int(np.clip((px - header["xllcorner"]) / cell, 0, cols - 1))
    r = int(np.clip(rows - 1 - (py - header["yllcorner"]) / cell, 0, rows - 1))
    return z[r, c]


k = 2
mean = np.full_like(slope, -1.0)
for r in range(k, rows - k):
    for c in range(k, cols - k):
        d = -np.array([gx[r, c], gy[r, c]])
        if np.linalg.norm(d) == 0:
            continue
        d /= np.linalg.norm(d)
        ex, ey = x[c] + RUNOUT_ROOM * d[0], y[r] + RUNOUT_ROOM * d[1]
        if not (x[0] < ex < x[-1] and y[-1] < ey < y[0]):
            continue
        path = [ground(x[c] + s * d[0], y[r] + s * d[1]) for s in np.arange(0, RUNOUT_ROOM, cell)]
        if np.max(np.diff(path)) > 2.0 or path[-1] > path[0] - 40:
            continue
        mean[r, c] = slope[r - k:r + k + 1, c - k:c + k + 1].mean()
r0, c0 = np.unravel_index(np.argmax(mean), mean.shape)
down = -np.array([gx[r0, c0], gy[r0, c0]])
down /= np.linalg.norm(down)
across = np.array([-down[1], down[0]])
u = (X - x[c0]) * down[0] + (Y - y[r0]) * down[1]
v = (X - x[c0]) * across[0] + (Y - y[r0]) * across[1]
e = (u / HALF_LENGTH) ** 2 + (v / HALF_WIDTH) ** 2
depth = np.where(e < 1, MAX_DEPTH * (1 - e), 0.0)
write_asc(HERE / "sliding_surface.asc", header, z - depth)
volume = depth.sum() * cell * cell
# Gravity tilted normal to the flank, for the deposit fill: the rain then settles into the scar
# instead of sliding out of it (the Xinmo study's tilted fill-and-remove).
g_tilt = -9.81 * np.array([-gx[r0, c0], -gy[r0, c0], 1.0]) / np.sqrt(1 + gx[r0, c0] ** 2 + gy[r0, c0] ** 2)
print(f"fill gravity normal to the flank: [{g_tilt[0]:.3f}, {g_tilt[1]:.3f}, {g_tilt[2]:.3f}]")
print(f"steepest flank at x = {x[c0]:.0f} m, y = {y[r0]:.0f} m: mean slope {mean[r0, c0]:.1f} deg, "
      f"facing {np.degrees(np.arctan2(down[0], down[1])) % 360:.0f} deg (azimuth); scar volume {volume:.0f} m3")
