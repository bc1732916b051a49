"""One metric of a calibration over one parameter (a curve) or two (a map), like seed 004's
Figs. 4, 6 and 7 (talus calibrate).

Usage: calibration_map.py OUT.png TABLE.csv TITLE XLABEL [YLABEL]
TABLE.csv: columns x,value (a curve) or x,y,value (a map); empty values are points whose run
failed or gave no value. The best point (least score) is marked when TABLE has a `best` column
with a 1 in its row.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt


def number(s):
    try:
        return float(s)
    except ValueError:
        return None


def main(out, table, title, xlabel, ylabel=None):
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    fig, ax = plt.subplots(figsize=(6.0, 4.5), dpi=120)
    if ylabel is None:
        pts = sorted((number(r["x"]), number(r["value"])) for r in rows if number(r["value"]) is not None)
        if pts:
            ax.plot(*zip(*pts), "o-", ms=4)
        for r in rows:
            if r.get("best") == "1" and number(r["value"]) is not None:
                ax.plot([number(r["x"])], [number(r["value"])], "*", ms=14, color="tab:red", label="best point")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(title)
    else:
        pts = [(number(r["x"]), number(r["y"]), number(r["value"])) for r in rows]
        good = [p for p in pts if p[2] is not None]
        xs = sorted({p[0] for p in good})
        ys = sorted({p[1] for p in good})
        if len(xs) >= 2 and len(ys) >= 2 and len(good) >= 3:
            tc = ax.tricontourf([p[0] for p in good], [p[1] for p in good], [p[2] for p in good], levels=12, cmap="viridis")
            fig.colorbar(tc, ax=ax, label=title)
            ax.plot([p[0] for p in good], [p[1] for p in good], "k.", ms=3)
        elif good:
            sc = ax.scatter([p[0] for p in good], [p[1] for p in good], c=[p[2] for p in good], cmap="viridis")
            fig.colorbar(sc, ax=ax, label=title)
        bad = [p for p in pts if p[2] is None]
        if bad:
            ax.plot([p[0] for p in bad], [p[1] for p in bad], "rx", ms=6, label="no value")
        for r in rows:
            if r.get("best") == "1":
                ax.plot([number(r["x"])], [number(r["y"])], "*", ms=14, color="tab:red", label="best point")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
    ax.set_title(title)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(*sys.argv[1:])
