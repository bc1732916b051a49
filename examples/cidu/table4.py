#!/usr/bin/env python3
"""Seed 000's Table 4 beside this example's: the ball friction against the movement distance,
deposit length and deposit width, from `talus calibrate` over table4_grid.toml.

  python3 table4.py [--run] [--talus PATH] [--jobs 2]

--run runs the calibration into cal_table4/ (about 10 minutes on 2 cores; finished points are
kept, so an interrupted run continues) and copies its results.csv to results/table4.csv.
Without it, the table and the plot are made from the committed results/table4.csv:
results/table4.md and results/table4.png.

The figures are talus analyze's (docs/analysis.md): movement distance = front_travel (how far
the front of the mass advanced along its travel direction, 0 when nothing moved farther than
two ball radii, as the seed's 0 for the frictions that held), deposit length and width along
and across that direction.
"""
import argparse
import csv
import pathlib
import shutil
import subprocess

HERE = pathlib.Path(__file__).resolve().parent

# Seed 000, Table 4: friction, movement distance, deposition length, deposition width [m].
SEED = [(0.3, 0, 0, 0), (0.2, 0, 0, 0), (0.1, 0, 0, 0), (0.05, 0, 0, 0), (0.04, 185.64, 170.21, 144.47),
        (0.03, 253.23, 182.65, 173.51), (0.02, 263.58, 189.25, 176.76), (0.01, 326.45, 201.63, 253.97)]
MEASURED = (259.78, 187.78, 174.17)


def run(talus, jobs):
    out = HERE / "cal_table4"
    subprocess.run([talus, "calibrate", str(HERE / "scenario.toml"), "--grid", str(HERE / "table4_grid.toml"), "--out", str(out),
                    "--jobs", str(jobs)], check=True)
    (HERE / "results").mkdir(exist_ok=True)
    shutil.copy(out / "results.csv", HERE / "results" / "table4.csv")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="store_true")
    ap.add_argument("--talus", default=str(HERE.parent.parent / "build" / "apps" / "talus" / "talus"))
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if a.run:
        run(a.talus, a.jobs)
    rows = {float(r["friction"]): r for r in csv.DictReader(open(HERE / "results" / "table4.csv"))}

    def fig(mu, key):
        r = rows.get(mu)
        if not r or r["status"] != "done" or r[key] == "":
            return "not run" if not r else r["status"]
        return f"{float(r[key]):.1f}"

    lines = ["| friction | movement distance (seed) | front travel (talus) | deposit length (seed) | (talus) | deposit width (seed) | (talus) |",
             "|---|---|---|---|---|---|---|"]
    for mu, dist, length, width in SEED:
        lines.append(f"| {mu:g} | {dist:.2f} | {fig(mu, 'front_travel')} | {length:.2f} | {fig(mu, 'deposit_length')} | {width:.2f} | "
                     f"{fig(mu, 'deposit_width')} |")
    lines.append(f"| measured | {MEASURED[0]:.2f} | | {MEASURED[1]:.2f} | | {MEASURED[2]:.2f} | |")
    (HERE / "results" / "table4.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(no matplotlib: no plot)")
        return
    fig_, axes = plt.subplots(1, 3, figsize=(12, 3.8), dpi=110)
    for ax, (key, title, col) in zip(axes, (("front_travel", "movement distance", 1), ("deposit_length", "deposit length", 2),
                                           ("deposit_width", "deposit width", 3))):
        mus = sorted(m for m in rows if rows[m]["status"] == "done" and rows[m][key] != "")
        ax.plot(mus, [float(rows[m][key]) for m in mus], "o-", label="talus (this stand-in slab)")
        ax.plot([s[0] for s in SEED], [s[col] for s in SEED], "s--", label="seed 000, Table 4 (PFC3D)")
        ax.axhline(MEASURED[col - 1], color="0.5", lw=0.8, ls=":", label="measured (seed)")
        ax.set_xscale("log")
        ax.set_xlabel("ball friction")
        ax.set_ylabel(f"{title} [m]")
        ax.set_title(title)
    axes[0].legend(fontsize=7)
    fig_.tight_layout()
    fig_.savefig(HERE / "results" / "table4.png")


if __name__ == "__main__":
    main()
