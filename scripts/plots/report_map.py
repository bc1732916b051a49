"""A run's deposit thickness map for talus report, with the observed deposit's outline.

Usage: report_map.py OUT.png TABLE.csv TITLE THRESHOLD
TABLE.csv: x,y,thickness[,observed] for every cell centre of the grid (x east, y north, m);
the outline is the observed thickness's THRESHOLD contour.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt
import numpy as np


def main(out, table, title, threshold):
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    xs = sorted({float(r["x"]) for r in rows})
    ys = sorted({float(r["y"]) for r in rows})
    ix = {x: i for i, x in enumerate(xs)}
    iy = {y: i for i, y in enumerate(ys)}
    z = np.full((len(ys), len(xs)), np.nan)
    obs = np.full((len(ys), len(xs)), np.nan) if rows and "observed" in rows[0] else None
    for r in rows:
        i, j = iy[float(r["y"])], ix[float(r["x"])]
        t = float(r["thickness"]) if r["thickness"] else np.nan
        z[i, j] = t if t > 0 else np.nan
        if obs is not None and r["observed"]:
            obs[i, j] = float(r["observed"])
    fig, ax = plt.subplots(figsize=(7.0, 5.0), dpi=110)
    mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="deposit thickness [m]")
    if obs is not None and np.nanmax(np.nan_to_num(obs, nan=0)) > float(threshold):
        ax.contour(xs, ys, np.nan_to_num(obs, nan=0), levels=[float(threshold)], colors="red", linewidths=1.2)
        ax.plot([], [], color="red", label="observed deposit")
        ax.legend(fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(*sys.argv[1:])
