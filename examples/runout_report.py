#!/usr/bin/env python3
"""Runout figures of a finished talus run, as a Markdown table (numpy only):

  python3 examples/runout_report.py OUT_DIR

From final_particles.csv (initial and final positions) and summary.json (deposit figures):
the travel direction is the mean horizontal displacement; the crown is the source's upslope
end (1st percentile along that direction, initial positions) and the toe the deposit's far
end (99th percentile, final positions, so that a few bouncing grains do not set it).
H / L is the fahrboeschung, from the crown's top to the toe; the centre of mass gives the
equivalent friction coefficient of the whole mass (its fall over its travel)."""
import json
import pathlib
import sys

import numpy as np

out = pathlib.Path(sys.argv[1])
names = open(out / "final_particles.csv").readline().strip().split(",")
raw = np.genfromtxt(out / "final_particles.csv", delimiter=",", skip_header=1, dtype=float, usecols=[names.index(c) for c in
                    ("x", "y", "z", "radius", "x0", "y0", "z0")])
x, y, z, r, x0, y0, z0 = raw.T
summary = json.loads((out / "summary.json").read_text())
d = np.array([np.mean(x - x0), np.mean(y - y0)])
d /= np.linalg.norm(d)
s0 = x0 * d[0] + y0 * d[1]
s1 = x * d[0] + y * d[1]
crown = np.argmin(np.abs(s0 - np.percentile(s0, 1)))
toe = np.argmin(np.abs(s1 - np.percentile(s1, 99)))
H = (z0[crown] + r[crown]) - (z[toe] - r[toe])
L = s1[toe] - s0[crown]
travel = np.hypot(x - x0, y - y0)
w = r ** 3
com_travel = np.hypot(np.average(x - x0, weights=w), np.average(y - y0, weights=w))
com_fall = np.average(z0 - z, weights=w)
azimuth = np.degrees(np.arctan2(d[0], d[1])) % 360
dep = summary.get("deposit", {})
vol = dep.get("volume_method", {})
surf = dep.get("surface_method", {})
body = summary["bodies"][0] if summary.get("bodies") else {}
rows = [
    ("particles", f"{len(x)}"),
    ("body volume (rasters) / from particles", f"{body.get('region_volume_m3', float('nan')):.0f} m3 / {body.get('volume_from_particles_m3', float('nan')):.0f} m3"),
    ("porosity (sampled)", f"{body.get('porosity', float('nan')):.3f}"),
    ("simulated time, stopped by", f"{summary['simulated_time']:.1f} s, {summary['stopped_by']}"),
    ("wall time (threads)", f"{summary['wall_seconds']:.1f} s ({summary['threads']})"),
    ("travel direction (azimuth)", f"{azimuth:.0f} deg"),
    ("runout L, crown to toe (horizontal)", f"{L:.0f} m"),
    ("fall H, crown to toe", f"{H:.0f} m"),
    ("H / L (fahrboeschung)", f"{H / L:.2f}"),
    ("centre of mass: travel, fall, fall / travel", f"{com_travel:.0f} m, {com_fall:.0f} m, {com_fall / com_travel:.2f}"),
    ("travel of particles: median, 99th percentile", f"{np.median(travel):.0f} m, {np.percentile(travel, 99):.0f} m"),
    (f"deposit area above {dep.get('threshold_m', float('nan')):g} m (volume / surface method)", f"{vol.get('area_m2', float('nan')):.0f} / {surf.get('area_m2', float('nan')):.0f} m2"),
    ("deposit thickness max / mean (volume method)", f"{vol.get('max_thickness_m', float('nan')):.1f} / {vol.get('mean_thickness_m', float('nan')):.1f} m"),
    ("deposit thickness max / mean (surface method)", f"{surf.get('max_thickness_m', float('nan')):.1f} / {surf.get('mean_thickness_m', float('nan')):.1f} m"),
    ("deposit volume (volume / surface method)", f"{vol.get('volume_m3', float('nan')):.0f} / {surf.get('volume_m3', float('nan')):.0f} m3"),
]
print("| figure | value |\n|---|---|")
for k, v in rows:
    print(f"| {k} | {v} |")
