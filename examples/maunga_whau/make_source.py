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
# The steepest outer flank: the largest slope averaged over 5 x 5 cells, among the places
# whose flow line (steepest descent, traced in 10 m steps) reaches gentle ground (below 6 deg)
# at least MARGIN metres inside the grid without climbing: room for the runout, no crater.
MARGIN = 80.0


def cell_of(px, py):
    c = int(np.clip((px - header["xllcorner"]) / cell, 0, cols - 1))
    r = int(np.clip(rows - 1 - (py - header["yllcorner"]) / cell, 0, rows - 1))
    return r, c


def has_room(r, c):
    px, py, z_last = x[c], y[r], z[r, c]
    for _ in range(200):
        rr, cc = cell_of(px, py)
        if not (x[0] + MARGIN < px < x[-1] - MARGIN and y[-1] + MARGIN < py < y[0] - MARGIN):
            return False
        if slope[rr, cc] < 6.0:
            return True
        d = -np.array([gx[rr, cc], gy[rr, cc]])
        px, py = px + 10.0 * d[0] / np.linalg.norm(d), py + 10.0 * d[1] / np.linalg.norm(d)
        rr, cc = cell_of(px, py)
        if z[rr, cc] > z_last + 1.0:
            return False
        z_last = z[rr, cc]
    return False


k = 2
mean = np.full_like(slope, -1.0)
for r in range(k, rows - k):
    for c in range(k, cols - k):
        if has_room(r, c):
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
