#!/usr/bin/env python3
"""Runs the Cidu-like slide for several ball friction coefficients (seed 000, Tables 3 and 4)
and prints, per friction, the anchor stages and the slide's figures.

  python3 run_frictions.py [--talus PATH] [--threads N] [--mu 0.01,0.03,0.1,0.2,0.3] [--no-run]

Each run is scenario.toml with the slide stage's ball friction (slab on slab, slab on the
bedding, contacts across joints) set to mu; results go to out_mu<mu>/ and results/frictions.csv.

Figures, from the run's own files:
  runout_m         farthest a slab particle got beyond the source's toe (x = 306 m), over the
                   slide's frames (1 s apart), and in the final state (runout_final_m)
  deposit_length_m, deposit_width_m   extent in x and y of the final slab particles
  run_up_m         highest a slab particle got on the opposite slope above the valley floor
                   (95 m), over the frames
  max_speed, max_mean_speed   over the slide (history.csv: fastest particle, mean of all)
  stop_time_s      time after the slide began when the mean speed fell below 0.1 m/s for good
"""
import argparse
import csv
import pathlib
import re
import subprocess
import sys
import xml.etree.ElementTree as ET


sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
from talus_frames import read_vtp_arrays  # noqa: E402  (examples/talus_frames.py)

HERE = pathlib.Path(__file__).resolve().parent
TOE_X, VALLEY_FLOOR, OPPOSITE_START = 306.1, 95.0, 390.0


def slide_scenario(mu):
    text = (HERE / "scenario.toml").read_text()
    slide = text.index('name            = "slide"')
    extra = (f'contacts        = [{{ groups = ["slab", "terrain"], friction = {mu} }}, {{ groups = ["slab", "slab"], friction = {mu} }}]\n'
             f"joint_friction  = {mu}\n")
    end = text.index("\n\n", slide)
    text = text[:end + 1] + extra + text[end + 1:]
    return re.sub(r'^dir    = "out"', f'dir    = "out_mu{mu}"', text, flags=re.M)


def frame_positions(path):
    """Particle positions of a talus frame."""
    return read_vtp_arrays(path)["position"]

def figures(out, mu):
    hist = list(csv.DictReader(open(out / "history.csv")))
    last_stage = max(int(float(r["stage"])) for r in hist)
    slide = [r for r in hist if int(float(r["stage"])) == last_stage]
    t0 = float(slide[0]["time"])
    stop = None
    for r in slide:
        if float(r["mean_speed"]) >= 0.1:
            stop = None
        elif stop is None:
            stop = float(r["time"]) - t0
    parts = [r for r in csv.DictReader(open(out / "final_particles.csv")) if r["group"] == "slab"]
    xs = [float(p["x"]) for p in parts]
    ys = [float(p["y"]) for p in parts]
    stages = list(csv.DictReader(open(out / "stages.csv")))
    failed = next((s for s in stages if s["ended_by"] != "equilibrium"), stages[-1])
    pvd = ET.parse(out / "frames.pvd")
    reach, run_up = -1e9, 0.0
    for ds in pvd.iter("DataSet"):
        if float(ds.get("timestep")) + 1e-9 < float(failed["start_s"]):
            continue
        x = frame_positions(out / ds.get("file"))
        reach = max(reach, float(x[:, 0].max()))
        on_slope = x[x[:, 0] > OPPOSITE_START]
        if len(on_slope):
            run_up = max(run_up, float(on_slope[:, 2].max()) - VALLEY_FLOOR)
    return {
        "mu": mu,
        "failed_at": next((s["name"] for s in stages if s["ended_by"] != "equilibrium"), "none"),
        "anchors_broken_percent_per_stage": " ".join(f'{float(s["anchors_broken_percent"]):.1f}' for s in stages),
        "runout_m": round(reach - TOE_X, 1),
        "runout_final_m": round(max(xs) - TOE_X, 1),
        "deposit_length_m": round(max(xs) - min(xs), 1),
        "deposit_width_m": round(max(ys) - min(ys), 1),
        "run_up_m": round(run_up, 1),
        "max_speed": round(max(float(r["max_speed"]) for r in slide), 2),
        "max_mean_speed": round(max(float(r["mean_speed"]) for r in slide), 2),
        "stop_time_s": round(stop, 1) if stop is not None else "still moving",
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--talus", default=str(HERE.parents[1] / "build" / "apps" / "talus" / "talus"))
    ap.add_argument("--threads", default="0")
    ap.add_argument("--mu", default="0.01,0.03,0.1,0.2,0.3")
    ap.add_argument("--no-run", action="store_true", help="only read the figures of existing out_mu*/ runs")
    args = ap.parse_args()
    rows = []
    for mu in [float(m) for m in args.mu.split(",")]:
        if not args.no_run:
            path = HERE / f"scenario_mu{mu}.toml"
            path.write_text(slide_scenario(mu))
            subprocess.run([args.talus, "-q", "run", str(path), "--overwrite", "--no-progress", "--threads", args.threads], check=True)
            path.unlink()
        rows.append(figures(HERE / f"out_mu{mu}", mu))
        print(rows[-1], flush=True)
    (HERE / "results").mkdir(exist_ok=True)
    with open(HERE / "results" / "frictions.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
