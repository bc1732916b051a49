"""L_H against one input of the traction-length calculator (talus traction-length --sweep --plot).

Usage: traction_sweep.py OUT.png TABLE.csv TITLE
TABLE.csv is what `talus traction-length --sweep` prints: the swept input first, then any tied
inputs, then L_H [m] (empty where no block length is bounded) and branch.
"""
import csv
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt


def main(out, table, title):
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    name = next(iter(rows[0]))
    x = [float(r[name]) for r in rows]
    fig, ax = plt.subplots(figsize=(6.5, 4.2), dpi=120)
    for branch, marker, label in (("x<=L0", "o", "L_H <= L0"), ("x>L0", "s", "L_H > L0")):
        pts = [(xi, float(r["L_H"])) for xi, r in zip(x, rows) if r["branch"] == branch]
        if pts:
            ax.plot(*zip(*pts), marker, ms=3.5, label=label)
    # Where no finite L_H exists, mark the input's value along the axis: stable below,
    # the whole slope sliding (f_p < tan alpha) above.
    for branch, y, marker, colour, label in (("stable", 0.0, "v", "tab:green", "stable: no traction instability"),
                                             ("whole-slope", 1.0, "^", "tab:red", "the whole slope slides")):
        xs = [xi for xi, r in zip(x, rows) if r["branch"] == branch]
        if xs:
            ax.plot(xs, [y] * len(xs), marker, color=colour, ms=5, transform=ax.get_xaxis_transform(), clip_on=False, label=label)
    ax.set_xlabel(name)
    ax.set_ylabel("lateral length of traction instability L_H [m]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title(textwrap.fill(title, 90), fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(*sys.argv[1:4])
