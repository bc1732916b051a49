#!/usr/bin/env python3
"""Runs the retrogressive slope (scenario.toml, or --full for scenario_full.toml), finds its tension
cracks with `talus cracks`, and compares the first with the calculator's L_H for the same
properties (`talus traction-length`). Writes results/ (or results_full/):

  summary.json       the first crack's distance from the face along the sliding surface, L_H,
                     the number of cracks through the upper layer, max displacement by time;
  cracks.csv         every crack trace (talus cracks --csv);
  displacement.png   the upper layer's largest displacement against time, with crack times;
  slope_<t>.png      the profile coloured by displacement at a few frames, crack traces drawn.

Needs numpy and matplotlib (scripts/install-deps.sh installs them) and talus on PATH or in
../../build/apps/talus/talus."""
import argparse
import csv
import json
import math
import pathlib
import re
import shutil
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import EllipseCollection
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import make_model as model  # noqa: E402  (the geometry and properties the scenarios were written with)
sys.path.insert(0, str(HERE.parent))
from talus_frames import read_vtp_arrays  # noqa: E402  (examples/talus_frames.py)

DEPTH = model.LAYERS[0][2]                     # the sliding surface: the upper layer's base [m below the ground]
FACE_X = model.interlayer_at_face()            # where it daylights in the cut face
H_NORMAL = DEPTH * math.cos(model.DIP)         # the upper layer's thickness normal to the bedding


def talus():
    built = HERE.parent.parent / "build" / "apps" / "talus" / "talus"
    return str(built) if built.exists() else (shutil.which("talus") or sys.exit("talus not found: build it (make build) or put it on PATH"))


def along_bedding_from_face(crack):
    """How far behind the face a crack reaches down to the sliding surface: its lower end, as a
    distance from the face along the bedding (x where the sliding surface daylights, minus the
    end's x, over cos(dip))."""
    low = min((crack["end_a"], crack["end_b"]), key=lambda e: e[2])
    return (FACE_X - low[0]) / math.cos(model.DIP), low[0]


def in_upper_layer(crack):
    """A crack across the upper layer: steeper than the bedding (a crack along it is the sliding
    surface opening, not a block breaking off) and centred between the sliding surface and the ground."""
    x, z = crack["centroid"][0], crack["centroid"][2]
    steep = crack["dip_deg"] >= 35  # the bedding dips 25 deg
    return steep and model.natural(x) - DEPTH - 0.5 < z <= float(model.ground(np.array([x]))[0]) + 0.5 and x < model.TOE_X


def record_segment(out, fresh):
    """Appends this talus invocation (its summary.json) to out/segments.json: a long run that was
    stopped and resumed reports the wall time of all its parts."""
    path = out / "segments.json"
    segments = [] if fresh or not path.exists() else json.loads(path.read_text())
    summary = json.loads((out / "summary.json").read_text())
    segments.append({k: summary.get(k) for k in ("wall_seconds", "resumed_from_time", "simulated_time", "stopped_by", "threads")})
    path.write_text(json.dumps(segments, indent=2) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="the seed's resolution (scenario_full.toml): hours")
    ap.add_argument("--resume", action="store_true", help="continue an interrupted run from its latest checkpoint (talus run --resume)")
    ap.add_argument("--no-run", action="store_true", help="analyse an existing output directory")
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args()
    scenario = HERE / ("scenario_full.toml" if args.full else "scenario.toml")
    out = HERE / ("out_full" if args.full else "out")
    results = HERE / ("results_full" if args.full else "results")
    results.mkdir(exist_ok=True)
    res = model.FULL if args.full else model.COARSE
    if not args.no_run:
        start = ["--resume", str(out)] if args.resume else [str(scenario), "--overwrite"]
        cmd = [talus(), "run"] + start + ["--no-progress"] + (["--threads", str(args.threads)] if args.threads else [])
        done = subprocess.run(cmd, cwd=HERE)
        record_segment(out, fresh=not args.resume)
        if done.returncode != 0:
            sys.exit(f"talus run exited with {done.returncode}; continue with --resume")
    summary = json.loads((out / "summary.json").read_text())
    segments = json.loads((out / "segments.json").read_text()) if (out / "segments.json").exists() else [summary]
    # Cracks of the tension breaks; a link of two diameters of the upper layer's disks; a trace
    # counts once it spans half the layer's thickness.
    link = 2 * (res["fine"][0] + res["fine"][1])
    min_length = 0.5 * H_NORMAL
    release = next((s for s in summary["stages"] if s["name"] == "release"), None)
    t0 = release["start_s"] if release else summary["stages"][-1]["end_s"]  # stopped during the release: it began there
    cracks = json.loads(subprocess.run([talus(), "-q", "cracks", str(out), "--link", str(link), "--min-length", str(min_length), "--after", str(t0), "--json",
                                        "--csv", str(results / "cracks.csv")], check=True, capture_output=True, text=True, cwd=HERE).stdout)
    upper = [c for c in cracks["cracks"] if in_upper_layer(c)]
    first = upper[0] if upper else None
    distance, x_hit = along_bedding_from_face(first) if first else (None, None)
    # The calculator for the same properties: the upper layer's bonds give the rock mass's tensile
    # strength, the interlayer's natural and disturbed strengths give c and f, the unit weight is
    # the packing's (solid density x g x (1 - porosity)).
    porosity = next(b["porosity"] for b in summary["bodies"] if b["name"] == "upper")
    gamma = 2600 * 9.81 * (1 - porosity) / 1000
    S = model.JOINT_S
    calc = json.loads(subprocess.run([talus(), "traction-length", "--alpha", "25", "--beta", "88", "--L0", str(model.L0), "--unit-weight", f"{gamma:.4f}",
                                      "--Sp", str(S), "--Sr", str(S), "--cp", str(model.INTER_CP), "--cr", str(model.INTER_CR),
                                      "--fp", str(model.INTER_FP), "--fr", str(model.INTER_FR), "--shape", "trapezoid", "--h", f"{H_NORMAL:.4f}", "--json"],
                                     check=True, capture_output=True, text=True).stdout)
    # The upper layer's largest displacement over time (its group monitor), from the release on.
    with open(out / "monitor_L1.csv", newline="") as f:
        mon = [r for r in csv.DictReader(f)]
    t = np.array([float(r["time"]) for r in mon])
    dmax = np.array([float(r["max_displacement"]) for r in mon])
    after = t >= t0
    report = {
        "particles": summary["particles"],
        "wall_time_s": round(sum(seg.get("wall_seconds", 0) for seg in segments), 1),
        "run_segments": len(segments),
        "release_at_s": t0,
        "bonds": summary.get("bonds"),
        "tension_breaks": cracks["breaks"],
        "cracks_through_upper_layer": len(upper),
        "first_crack": None if not first else {
            "formed_s_after_release": round(first["formed_at"] - t0, 3),
            "distance_from_face_along_bedding_m": round(distance, 2),
            "lower_end_x_m": round(x_hit, 2),
            "dip_deg": round(first["dip_deg"], 1),
            "length_m": round(first["length_m"], 2),
        },
        "crack_times_s_after_release": [round(c["formed_at"] - t0, 3) for c in upper],
        "crack_distances_from_face_m": [round(along_bedding_from_face(c)[0], 2) for c in upper],
        "calculator": {"unit_weight_kN_m3": round(gamma, 2), "S_kPa": S, "h_m": round(H_NORMAL, 3), "L_H_m": calc["L_H"], "branch": calc["branch"]},
        "max_displacement_m": {f"{tt - t0:.1f}": round(float(np.interp(tt, t, dmax)), 3) for tt in np.linspace(t0, t[-1], 6)},
    }
    (results / "summary.json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))

    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=120)
    ax.plot(t[after] - t0, dmax[after], label="largest displacement of the upper layer")
    for k, c in enumerate(upper):
        ax.axvline(c["formed_at"] - t0, color="tab:red", lw=0.8, alpha=0.6, label="a tension crack crosses half the layer" if k == 0 else None)
    ax.set_xlabel("time after the release [s]")
    ax.set_ylabel("displacement [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(results / "displacement.png")
    plt.close(fig)

    # The profile at a few frames: particles coloured by displacement since the release, the
    # crack traces formed by then.
    frames = sorted(out.glob("frame_*.vtp"))
    times = [float(m) for m in re.findall(r'timestep="([^"]+)"', (out / "frames.pvd").read_text())]
    picks = [k for k, tt in enumerate(times) if tt >= t0]
    picks = sorted({picks[0], picks[len(picks) // 3], picks[2 * len(picks) // 3], picks[-1]}) if picks else []
    for k in picks:
        a = read_vtp_arrays(frames[k])
        pts = a["position"]
        disp = np.linalg.norm(a["displacement"], axis=1)
        fig, ax = plt.subplots(figsize=(11, 6.2), dpi=100)
        # Each disk at its true size, so the gaps between the blocks show.
        sc = EllipseCollection(2 * a["radius"], 2 * a["radius"], 0, units="xy", offsets=pts[:, [0, 2]], offset_transform=ax.transData,
                               array=disp, cmap="viridis", linewidths=0)
        sc.set_clim(0, max(0.05, float(np.percentile(disp, 99.5))))
        ax.add_collection(sc)
        for c in upper:
            if c["formed_at"] <= times[k] + 1e-9:
                ax.plot([c["end_a"][0], c["end_b"][0]], [c["end_a"][2], c["end_b"][2]], color="tab:red", lw=1.5)
        ax.set_xlim(0, model.LENGTH)
        ax.set_ylim(0, 70)
        ax.set_aspect("equal")
        ax.set_title(f"t = {times[k] - t0:.2f} s after the release (red: tension cracks)", fontsize=9)
        fig.colorbar(sc, ax=ax, label="displacement since the release [m]")
        fig.tight_layout()
        fig.savefig(results / f"slope_{times[k] - t0:05.2f}s.png")
        plt.close(fig)


if __name__ == "__main__":
    main()
