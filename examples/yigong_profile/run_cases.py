#!/usr/bin/env python3
"""Runs the Yigong-like profile four ways, as in the seed's Fig. 12: with the Yigong law
(scenario.toml as it is) and with constant friction at the peak (0.64), the steady state (0.1)
and the mean of the two (0.37), then writes results/ and prints the figures.

  python3 run_cases.py [--talus PATH] [--threads N] [--no-run]

results/cases.csv     per case: runout (the deposit front, 99th percentile of the final x, from
                      the crown at x = 700 m), front elevation, Heim ratio H / L (crown top to
                      front), duration (time until the fastest particle is below 0.5 m/s),
                      peak speeds, and for the law the time the source's mean friction took
                      to lose 95 % of its fall from 0.64 to 0.1
results/ball<k>.csv   the monitored balls #1-#4 in the law case: time, speed, displacement,
                      normal stress (MPa), friction
results/ball<k>.png   the same as plots; results/mean_friction.png the first 20 s of the
                      source's and the erodible layer's mean friction; results/deposits.png the
                      final particles of every case over the bed
"""
import argparse
import csv
import json
import os
import pathlib
import re
import subprocess

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CROWN_X = 700.0   # where the source begins (make_rasters.py SOURCE)
CASES = [("yigong", None), ("peak", 0.64), ("steady", 0.1), ("mean", 0.37)]


def scenario(case, mu):
    text = (HERE / "scenario.toml").read_text()
    if mu is not None:
        text = text.replace('friction = "yigong"', f"friction = {mu}")
    return re.sub(r'^dir    = "out"', f'dir    = "out_{case}"', text, flags=re.M)


def read_csv(path):
    rows = list(csv.DictReader(open(path)))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k != "group"}, rows


def figures(case):
    out = HERE / f"out_{case}"
    summary = json.load(open(out / "summary.json"))
    final, rows = read_csv(out / "final_particles.csv")
    source = np.array([r["group"] == "source" for r in rows])
    front = np.percentile(final["x"], 99)
    k = int(np.argmin(np.abs(final["x"] - front)))
    crown_top = final["z0"][source].max()
    hist, _ = read_csv(out / "history.csv")
    res = {
        "case": case,
        "runout_m": round(front - CROWN_X, 1),
        "front_x_m": round(front, 1),
        "front_z_m": round(final["z"][k], 1),
        "heim_ratio": round((crown_top - final["z"][k]) / (front - CROWN_X), 3),
        "duration_s": round(summary["simulated_time"], 1),
        "stopped_by": summary["stopped_by"],
        "max_speed_m_s": round(hist["max_speed"].max(), 1),
        "max_mean_speed_m_s": round(hist["mean_speed"].max(), 1),
        "wall_s": round(summary["wall_seconds"], 1),
    }
    if case == "yigong":
        mon, _ = read_csv(out / "monitor_source.csv")
        steady = 0.1 + 0.05 * 0.54
        below = np.nonzero(mon["friction"] <= steady)[0]
        res["friction_95pct_fall_s"] = round(mon["time"][below[0]], 2) if len(below) else None
        res["mean_friction_at_5s"] = round(float(np.interp(5.0, mon["time"], mon["friction"])), 3)
        for k in range(1, 5):  # the seed: 0.7, 2.8, 1.1 and 0.8 s for its balls #1-#4
            ball, _ = read_csv(out / f"monitor_ball{k}.csv")
            below = np.nonzero(ball["friction"] <= steady)[0]
            res[f"ball{k}_friction_95pct_fall_s"] = round(ball["time"][below[0]], 2) if len(below) else None
            res[f"ball{k}_peak_speed_m_s"] = round(ball["speed"].max(), 1)
            res[f"ball{k}_peak_speed_at_s"] = round(ball["time"][np.argmax(ball["speed"])], 1)
            res[f"ball{k}_peak_stress_MPa"] = round(ball["normal_stress"].max() * 1e-6, 1)
    return res


def plots():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out, res = HERE / "out_yigong", HERE / "results"
    for k in range(1, 5):
        m, _ = read_csv(out / f"monitor_ball{k}.csv")
        disp = np.sqrt(m["dx"] ** 2 + m["dy"] ** 2 + m["dz"] ** 2)
        with open(res / f"ball{k}.csv", "w") as f:
            f.write("time_s,speed_m_s,displacement_m,normal_stress_MPa,friction\n")
            for row in zip(m["time"], m["speed"], disp, m["normal_stress"] * 1e-6, m["friction"]):
                f.write(",".join(f"{v:.6g}" for v in row) + "\n")
        fig, ax = plt.subplots(4, 1, figsize=(7, 8), sharex=True, dpi=110)
        for a, y, label in zip(ax, [m["speed"], disp, m["normal_stress"] * 1e-6, m["friction"]],
                               ["speed [m/s]", "displacement [m]", "normal stress [MPa]", "friction [-]"]):
            a.plot(m["time"], y, lw=0.8)
            a.set_ylabel(label)
            a.grid(alpha=0.3)
        ax[-1].set_xlabel("time [s]")
        ax[0].set_title(f"monitored ball #{k} (Yigong law)")
        fig.tight_layout()
        fig.savefig(res / f"ball{k}.png")
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5), dpi=110)
    for name, label in [("source", "source"), ("all_erodible", "erodible layer")]:
        m, _ = read_csv(out / f"monitor_{name}.csv")
        keep = m["time"] <= 20
        ax.plot(m["time"][keep], m["friction"][keep], label=label)
    ax.axhline(0.1, color="k", lw=0.5, ls="--")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("mean friction [-]")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(res / "mean_friction.png")
    plt.close(fig)
    bed = np.loadtxt(HERE / "bed.asc", skiprows=6)[1]
    xb = (np.arange(len(bed)) + 0.5) * 20.0
    fig, ax = plt.subplots(figsize=(10, 3.5), dpi=110)
    ax.plot(xb, bed, "k", lw=1)
    for case, _ in CASES:
        final, _ = read_csv(HERE / f"out_{case}" / "final_particles.csv")
        ax.plot(final["x"], final["z"], ".", ms=2, label=case)
    first, _ = read_csv(out / "final_particles.csv")
    ax.plot(first["x0"], first["z0"], ".", ms=1, color="0.6", label="initial")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.legend(markerscale=4)
    fig.tight_layout()
    fig.savefig(res / "deposits.png")
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--talus", default=os.environ.get("TALUS", str(HERE.parents[1] / "build/apps/talus/talus")))
    ap.add_argument("--threads", default="2")
    ap.add_argument("--no-run", action="store_true", help="only read the runs' outputs")
    args = ap.parse_args()
    if not args.no_run:
        for case, mu in CASES:
            path = HERE / f"scenario_{case}.toml"
            path.write_text(scenario(case, mu))
            subprocess.run([args.talus, "-q", "run", str(path), "--threads", args.threads, "--overwrite", "--no-progress"], check=True)
            path.unlink()
    (HERE / "results").mkdir(exist_ok=True)
    rows = [figures(case) for case, _ in CASES]
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(HERE / "results" / "cases.csv", "w") as f:
        f.write(",".join(keys) + "\n")
        for r in rows:
            f.write(",".join("" if r.get(k) is None else str(r.get(k)) for k in keys) + "\n")
    for r in rows:
        print(r)
    plots()


if __name__ == "__main__":
    main()
