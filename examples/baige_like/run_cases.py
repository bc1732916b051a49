#!/usr/bin/env python3
"""Runs the Baige-like slide with the seed's two best fits and writes the figures beside the
seed's (seed 004: Drucker-Prager c = 15 kPa, tan phi = 0.19; rheological DP c = 15 kPa,
tan phi = 0.15).

  python3 run_cases.py [--talus PATH] [--threads N] [--dx 20] [--cases dp,rdp] [--no-run]

Each case is scenario.toml with its material (and, for RDP, the sound speed) replaced and
[sph] dx set; it runs into out_<case>_<dx>m/, then `talus analyze` reads it. From the run's own
files, into results/:

  cases_<dx>m.csv    one row per case: the figures of the table below
  table_<dx>m.md     that table beside the seed's numbers (README.md quotes it)
  sections_<case>_<dx>m.csv   speed and vertical stress of the particles near section A-A
                     (along the slide's axis, y = 1400 m) and B-B (across the slope, x = 1800 m)
                     at every frame (5 s apart)
  section_A_<dx>m.png, section_B_<dx>m.png   those sections at 10, 20, 30, 50 s, both cases,
                     coloured by speed; stress_B_<dx>m.png: -sigma_zz against depth on B-B
  forces_<dx>m.png   forces.csv of both cases
  <case>_<dx>m_deposit_thickness.tif, <case>_<dx>m_forces.csv   copies of the run's own

Figures:
  peak speed         fastest particle over the run (history.csv max_speed) and its time
  peak mean speed    history.csv mean_speed
  surface speed at 30 s / 50 s   fastest particle within 1.5 dx of section A-A at that frame
                     (the seed's Fig. 9: DP about 75 and 50 m/s, RDP about 65 and 30 m/s)
  run-up             highest a particle got on the opposite bank (x > 2259 m, where it starts
                     rising from the river at 2900 m) above the river, over the frames
  deposit            area above 1 m, max and mean thickness (summary.json, volume method);
                     length along the travel direction and width across it (talus analyze)
  runout, H/L        talus analyze (runout from the source's rear to the deposit's front;
                     apparent friction: fahrboeschung)
  peak |F|           largest force of the slide on the ground (forces.csv) and its vertical part
"""
import argparse
import csv
import json
import math
import pathlib
import re
import shutil
import subprocess
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from talus_frames import frames  # noqa: E402  (examples/talus_frames.py)
RIVER_Z, OPPOSITE_X = 2900.0, 2259.0       # make_rasters.py: the river, where the far bank starts
SECTION_A_Y, SECTION_B_X = 1400.0, 1800.0   # A-A: the slide's axis; B-B: across the lower slope

CASES = {
    "dp": {
        "label": "DP, c = 15 kPa, tan phi = 0.19",
        "material": None,  # scenario.toml's own
        "sound_speed": None,
    },
    "rdp": {
        "label": "RDP, c = 15 kPa, tan phi = 0.15",
        "material": '''[[material]]
name            = "debris"
model           = "rheological_dp"
density         = "2000 kg/m3"
cohesion        = "15 kPa"
friction_angle  = "8.531 deg"     # tan phi = 0.15
regularization  = 100             # m [1/s], Eq. 8's default
''',
        # A fluid's pressure comes from the equation of state: 400 m/s keeps the density within
        # (70 / 400)^2 = 3 % at the seed's peak speeds (auto would give 10 sqrt(2 g H) = 1400 m/s).
        "sound_speed": '"400 m/s"',
    },
}

# The seed's figures (seed 004, section 4 and Figs. 5, 8, 9, 10), for the table.
SEED = {
    "particles": "about 3 million (3.3 m)",
    "surface_30": "DP about 75, RDP about 65",
    "surface_50": "DP about 50, RDP about 30",
    "peak": "over 60 (Fig. 10)",
    "deposit": "max thickness 94 m (observed); DP spreads wider than RDP",
    "runup": "a significant climb-up with DP; RDP relatively flat at 50 s",
}


def talus_binary(arg):
    if arg:
        return arg
    built = HERE.parent.parent / "build" / "apps" / "talus" / "talus"
    return str(built) if built.exists() else (shutil.which("talus") or sys.exit("talus not found: build it (make build) or put it on PATH"))


def case_scenario(case, dx):
    text = (HERE / "scenario.toml").read_text()
    spec = CASES[case]
    if spec["material"]:
        start = text.index("[[material]]")
        end = text.index("\n\n", start)
        text = text[:start] + spec["material"].rstrip("\n") + text[end:]
    if spec["sound_speed"]:
        text = text.replace('boundary             = "no_slip"', f'boundary             = "no_slip"\nsound_speed          = {spec["sound_speed"]}')
    text = re.sub(r'^dx\s*=\s*"[^"]*"', f'dx                   = "{dx:g} m"', text, count=1, flags=re.M)
    text = re.sub(r'^dir\s*=\s*"out"', f'dir          = "out_{case}_{dx:g}m"', text, count=1, flags=re.M)
    path = HERE / f"scenario_{case}_{dx:g}m.toml"
    path.write_text(text)
    return path


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] != "" else math.nan for r in rows]) for k in rows[0]} if rows else {}


def figures(case, dx, out):
    summary = json.loads((out / "summary.json").read_text())
    analysis = json.loads((out / "analysis.json").read_text())
    history = read_csv(out / "history.csv")
    forces = read_csv(out / "forces.csv")
    k = int(np.nanargmax(history["max_speed"]))
    km = int(np.nanargmax(history["mean_speed"]))
    f = np.sqrt(forces["fx"] ** 2 + forces["fy"] ** 2 + forces["fz"] ** 2)
    weight = float(np.abs(forces["fz"][0])) if len(f) else math.nan
    kf = int(np.argmax(f)) if len(f) else 0
    runup, surface, sections = 0.0, {}, []
    for t, a in frames(out):
        x = a["position"]
        v = np.linalg.norm(a["velocity"], axis=1)
        far = x[:, 0] > OPPOSITE_X
        if far.any():
            runup = max(runup, float(x[far, 2].max()) - RIVER_Z)
        near_a = np.abs(x[:, 1] - SECTION_A_Y) < 1.5 * dx
        near_b = np.abs(x[:, 0] - SECTION_B_X) < 1.5 * dx
        surface[round(t)] = float(v[near_a].max()) if near_a.any() else 0.0
        szz = a["stress"][:, 2] if "stress" in a else np.full(len(v), math.nan)
        for name, sel, along in (("A-A", near_a, 0), ("B-B", near_b, 1)):
            for i in np.flatnonzero(sel):
                sections.append((t, name, x[i, along], x[i, 2], v[i], szz[i]))
    deposit = summary.get("deposit", {}).get("volume_method", {})
    row = {
        "case": case, "dx_m": dx, "particles": summary["particles"],
        "removed": summary["sph"]["removed_out_of_domain"] + summary["sph"]["removed_nonphysical_density"],
        "steps": summary["steps"], "wall_s": round(summary["wall_seconds"], 1), "threads": summary["threads"],
        "peak_speed": history["max_speed"][k], "peak_speed_t": history["time"][k],
        "peak_mean_speed": history["mean_speed"][km], "peak_mean_speed_t": history["time"][km],
        "surface_speed_30": surface.get(30, math.nan), "surface_speed_50": surface.get(50, math.nan),
        "runup_m": runup,
        "deposit_area_m2": deposit.get("area_m2", math.nan),
        "deposit_max_m": deposit.get("max_thickness_m", math.nan), "deposit_mean_m": deposit.get("mean_thickness_m", math.nan),
        "deposit_length_m": analysis["deposit"]["length_m"], "deposit_width_m": analysis["deposit"]["width_m"],
        "runout_m": analysis.get("runout_m", math.nan), "apparent_friction": analysis.get("apparent_friction", math.nan),
        "peak_force_over_weight": f[kf] / weight if len(f) else math.nan, "peak_force_t": forces["time"][kf] if len(f) else math.nan,
        "final_kinetic_J": summary["energy_J"]["kinetic"],
    }
    with open(HERE / "results" / f"sections_{case}_{dx:g}m.csv", "w") as fh:
        fh.write("time,section,s_m,z_m,speed_m_s,sigma_zz_Pa\n")
        for t, name, s, z, v, szz in sections:
            fh.write(f"{t:g},{name},{s:.2f},{z:.2f},{v:.3f},{szz:.1f}\n")
    return row


def write_table(rows, dx):
    by = {r["case"]: r for r in rows}
    dp, rdp = by.get("dp"), by.get("rdp")

    def both(key, fmt="{:.0f}"):
        return " / ".join(fmt.format(r[key]) if r else "-" for r in (dp, rdp))

    km2 = " / ".join(f"{r['deposit_area_m2'] / 1e6:.2f}" if r else "-" for r in (dp, rdp))
    lines = [
        f"| figure (dx = {dx:g} m) | talus DP / RDP | seed 004 (LOQUAT, 3.3 m) |",
        "|---|---|---|",
        f"| particles (removed) | {both('particles')} ({both('removed')}) | {SEED['particles']} |",
        f"| peak speed [m/s] (at t [s]) | {both('peak_speed', '{:.1f}')} ({both('peak_speed_t')}) | {SEED['peak']} |",
        f"| peak mean speed [m/s] | {both('peak_mean_speed', '{:.1f}')} | - |",
        f"| fastest on section A-A at 30 s [m/s] | {both('surface_speed_30', '{:.1f}')} | {SEED['surface_30']} |",
        f"| fastest on section A-A at 50 s [m/s] | {both('surface_speed_50', '{:.1f}')} | {SEED['surface_50']} |",
        f"| run-up on the opposite bank above the river [m] | {both('runup_m')} | {SEED['runup']} |",
        f"| deposit area above 1 m [km2] | {km2} | - |",
        f"| deposit thickness max [m] | {both('deposit_max_m', '{:.1f}')} | {SEED['deposit']} |",
        f"| deposit thickness mean [m] | {both('deposit_mean_m', '{:.1f}')} | - |",
        f"| deposit length along the path [m] | {both('deposit_length_m')} | - |",
        f"| deposit width across the path [m] | {both('deposit_width_m')} | DP spreads wider than RDP |",
        f"| runout [m], H/L | {both('runout_m')}, {both('apparent_friction', '{:.2f}')} | - |",
        f"| peak force on the ground / weight (at t [s]) | {both('peak_force_over_weight', '{:.2f}')} ({both('peak_force_t')}) | Fig. 8 |",
        f"| steps, wall time [s] (threads) | {both('steps')}, {both('wall_s')} ({both('threads')}) | 1-2 h for 100 s on one GPU |",
    ]
    text = "\n".join(lines) + "\n"
    (HERE / "results" / f"table_{dx:g}m.md").write_text(text)
    print(text)


def plots(rows, dx):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plots")
        return
    sys.path.insert(0, str(HERE))
    import make_rasters as model
    times = (10, 20, 30, 50)
    data = {row["case"]: read_csv_rows(HERE / "results" / f"sections_{row['case']}_{dx:g}m.csv") for row in rows}

    def at(case, section, t):
        """The section's points at the frame nearest t."""
        frame_times = sorted({float(d["time"]) for d in data[case]})
        if not frame_times:
            return []
        near = min(frame_times, key=lambda f: abs(f - t))
        return [d for d in data[case] if float(d["time"]) == near and d["section"] == section]

    for section, along, ground in (("A-A", "x [m]", lambda s: model.profile(s) + model.trough(s, model.AXIS_Y)),
                                   ("B-B", "y [m]", lambda s: model.profile(SECTION_B_X) + model.trough(SECTION_B_X, s))):
        fig, axes = plt.subplots(len(rows), len(times), figsize=(4 * len(times), 3.2 * len(rows)), squeeze=False)
        span = np.linspace(0, 3600 if section == "A-A" else 2800, 361)
        for r, row in enumerate(rows):
            for c, t in enumerate(times):
                ax = axes[r][c]
                pts = at(row["case"], section, t)
                if pts:
                    sc = ax.scatter([float(d["s_m"]) for d in pts], [float(d["z_m"]) for d in pts], c=[float(d["speed_m_s"]) for d in pts],
                                    s=8, cmap="viridis", vmin=0, vmax=80)
                    fig.colorbar(sc, ax=ax, label="speed [m/s]")
                ax.plot(span, [ground(v) for v in span], "k-", lw=0.8)
                ax.set_title(f"{row['case'].upper()} {section}, t = {t} s")
                ax.set_xlabel(along)
                ax.set_ylabel("z [m]")
        fig.tight_layout()
        fig.savefig(HERE / "results" / f"section_{section[0]}_{dx:g}m.png", dpi=80)
        plt.close(fig)
    # Vertical stress against depth below the flow's surface on B-B (seed Fig. 10: about linear).
    fig, axes = plt.subplots(1, len(rows), figsize=(5 * len(rows), 4), squeeze=False)
    for r, row in enumerate(rows):
        ax = axes[0][r]
        for t in (20, 30, 50):
            pts = at(row["case"], "B-B", t)
            if not pts:
                continue
            z = np.array([float(d["z_m"]) for d in pts])
            szz = np.array([float(d["sigma_zz_Pa"]) for d in pts])
            ax.plot(z.max() - z, -szz / 1e6, ".", ms=4, label=f"t = {t} s")
        ax.set_title(f"{row['case'].upper()} B-B: vertical stress")
        ax.set_xlabel("depth below the section's top particle [m]")
        ax.set_ylabel("-sigma_zz [MPa]")
        ax.legend()
    fig.tight_layout()
    fig.savefig(HERE / "results" / f"stress_B_{dx:g}m.png", dpi=80)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    for row in rows:
        f = read_csv(HERE / "results" / f"{row['case']}_{dx:g}m_forces.csv")
        ax.plot(f["time"], f["fz"] / 1e9, label=f"{row['case'].upper()} fz")
        ax.plot(f["time"], f["fx"] / 1e9, "--", label=f"{row['case'].upper()} fx")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force of the slide on the ground [GN]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(HERE / "results" / f"forces_{dx:g}m.png", dpi=80)
    plt.close(fig)


def read_csv_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--talus")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--dx", type=float, default=20.0)
    ap.add_argument("--cases", default="dp,rdp")
    ap.add_argument("--no-run", action="store_true", help="only read existing out_* directories")
    args = ap.parse_args()
    talus = talus_binary(args.talus)
    (HERE / "results").mkdir(exist_ok=True)
    rows = []
    for case in args.cases.split(","):
        scenario = case_scenario(case, args.dx)
        out = HERE / f"out_{case}_{args.dx:g}m"
        if not args.no_run:
            subprocess.run([talus, "run", str(scenario), "--out", str(out), "--overwrite", "--threads", str(args.threads), "--no-progress"], check=True)
        subprocess.run([talus, "-q", "analyze", str(out)], check=True, stdout=subprocess.DEVNULL)
        rows.append(figures(case, args.dx, out))
        shutil.copy(out / "deposit_thickness.tif", HERE / "results" / f"{case}_{args.dx:g}m_deposit_thickness.tif")
        shutil.copy(out / "forces.csv", HERE / "results" / f"{case}_{args.dx:g}m_forces.csv")
    with open(HERE / "results" / f"cases_{args.dx:g}m.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    write_table(rows, args.dx)
    plots(rows, args.dx)


if __name__ == "__main__":
    main()
