#!/usr/bin/env python3
"""Seed 003's figures beside this example's: the erodible-bed and rigid-bed runs, through
`talus analyze`, into results/figures.md (the README's tables).

  python3 run.py [--run] [--coarse] [--talus PATH] [--threads 2]

--run runs both scenarios (scenario.toml, scenario_rigid.toml) into out_erodible/ and
out_rigid/, analyses them and copies what the tables need into results/erodible/ and
results/rigid/ (full scale: about an hour on 2 cores, see the README); the tables go into
results/figures.md and, at full scale, between the README's markers. --coarse runs the
demonstration scale instead (source spheres of 8 m, colluvium 7-9 m, 25 s of release: about a
minute) into results_coarse/. Without --run the tables are made from the committed results.

Times are from the release (the start of stage "release"), as the seed's. The whole-mass mean
speed is kinematics.csv's mean_speed_by_mass over the source and the colluvium together.
"""
import argparse
import csv
import json
import math
import pathlib
import shutil
import subprocess

HERE = pathlib.Path(__file__).resolve().parent
CASES = {"erodible": "scenario.toml", "rigid": "scenario_rigid.toml"}
KEPT = ["summary.json", "analysis.json", "kinematics.csv", "stages.csv", "entrainment.csv"]

# Seed 003's figures (Table 2, section 4, Figs. 11-15).
SEED_TABLE2 = {
    "erodible": {"P_h": (518.6, 2646.9, 3416.7), "P_d": (846.8, 197.3, 2314.9), "C_s": (556.7, 2572.2, 3296.0), "C_d": (912.3, 1073.0, 2429.3),
                 "apparent": 0.448, "equivalent": 0.563},
    "rigid": {"P_h": (518.6, 2646.9, 3416.7), "P_d": (1077.0, 265.5, 2296.7), "C_s": (556.7, 2572.2, 3296.0), "C_d": (1106.2, 675.5, 2316.6),
              "apparent": 0.457, "equivalent": 0.496},
}


def coarse_text(text):
    """The demonstration scale: 8 m source spheres, 7-9 m colluvium, 25 s of release."""
    text = text.replace('radius = "2.5 m"', 'radius = "8 m"')
    text = text.replace('radius_min = "2.0 m", radius_max = "3.2 m"', 'radius_min = "7 m", radius_max = "9 m"')
    return text.replace('duration = "120 s"', 'duration = "25 s"')


def run_case(name, scenario, talus, threads, coarse, results):
    text = (HERE / scenario).read_text()
    if coarse:
        text = coarse_text(text)
    toml = HERE / f"_{name}.toml"  # beside the rasters, which the scenario names relatively
    toml.write_text(text)
    out = HERE / f"out_{name}"
    try:
        subprocess.run([talus, "run", str(toml), "--out", str(out), "--overwrite", "--no-progress", "--threads", str(threads)], check=True)
    finally:
        toml.unlink()
    groups = ["--groups", "source"] + (["--bed", "colluvium"] if name == "erodible" else [])
    subprocess.run([talus, "analyze", str(out), *groups], check=True)
    dest = results / name
    dest.mkdir(parents=True, exist_ok=True)
    for f in KEPT:
        if (out / f).exists():
            shutil.copy(out / f, dest / f)


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def release_time(case_dir):
    for r in rows(case_dir / "stages.csv"):
        if r["name"] == "release":
            return float(r["start_s"])
    raise SystemExit(f"{case_dir}: no stage named release in stages.csv")


def whole_mass_speed(case_dir, t0):
    """(time from release, mass-weighted mean speed of every free group) at each history time."""
    by_time = {}
    for r in rows(case_dir / "kinematics.csv"):
        t = float(r["time"]) - t0
        if t < -1e-9:
            continue
        m, v = float(r["mass_kg"]), float(r["mean_speed_by_mass"])
        s = by_time.setdefault(round(t, 6), [0.0, 0.0])
        s[0] += m * v
        s[1] += m
    return sorted((t, s[0] / s[1]) for t, s in by_time.items() if s[1] > 0)


def two_peaks(series):
    """The first local peak (after which the speed falls below 90 % of it) and the highest after that fall."""
    first, fell = None, None
    for k, (t, v) in enumerate(series):
        if first is None or v > first[1]:
            if fell is None:
                first = (t, v)
        if first is not None and fell is None and v < 0.9 * first[1]:
            fell = k
    if fell is None:
        return first, None
    second = max(series[fell:], key=lambda p: p[1])
    return first, second


def main_sliding_time(series, fraction=0.1):
    """From the release until the whole-mass mean speed is below `fraction` of its peak for good."""
    peak = max(v for _, v in series)
    since = None
    for t, v in series:
        if v < fraction * peak:
            if since is None:
                since = t
        else:
            since = None
    return since


def fmt_point(p):
    return "(" + ", ".join(f"{c:.1f}" for c in p) + ")"


def figures(results):
    out = {}
    for name in CASES:
        d = results / name
        if not (d / "summary.json").exists():
            continue
        s = json.loads((d / "summary.json").read_text())
        a = json.loads((d / "analysis.json").read_text())
        t0 = release_time(d)
        speed = whole_mass_speed(d, t0)
        p1, p2 = two_peaks(speed)
        f = {"summary": s, "analysis": a, "release": t0, "peak1": p1, "peak2": p2, "main_sliding": main_sliding_time(speed),
             "duration": speed[-1][0] if speed else 0}
        if (d / "entrainment.csv").exists():
            ent = [r for r in rows(d / "entrainment.csv") if 0 <= float(r["time"]) - t0 <= 17.0]
            f["thrust"] = max(ent, key=lambda r: float(r["thrust_N"]))
            f["shear"] = max(ent, key=lambda r: float(r["shear_N"]))
            f["impulse_ratio"] = sum(float(r["thrust_N"]) for r in ent) / max(1e-9, sum(float(r["shear_N"]) for r in ent))
            late = [r for r in ent if float(r["time"]) - t0 >= 10.0]
            f["late_ratio"] = (sum(float(r["thrust_N"]) for r in late) / max(1e-9, sum(float(r["shear_N"]) for r in late))) if late else None
            # While the source ploughs the apron (thrust, within the first 17 s), as the seed's Fig. 13A.
            ploughing = sorted(float(r["failure_surface_deg"]) for r in ent if float(r["thrust_N"]) > 0 and r["failure_surface_deg"] != "nan")
            f["surface"] = ploughing[len(ploughing) // 2] if ploughing else None
            f["surface_range"] = (ploughing[0], ploughing[-1], len(ploughing)) if ploughing else None
            f["entrained_first_17s"] = float(ent[-1]["entrained_volume_m3"]) if ent else 0.0
        out[name] = f
    return out


def agree(ours, seed, tolerance):
    return "yes" if ours is not None and abs(ours - seed) <= tolerance * abs(seed) else "no"


def write_tables(results, scale):
    F = figures(results)
    if not F:
        raise SystemExit(f"no results in {results}; run with --run")
    lines = [f"<!-- written by run.py from {results.name}/: do not edit -->", "", f"Scale: {scale}.", ""]
    lines += ["### Table 2: kinematic parameters", "", "| | seed, erodible | talus, erodible | seed, rigid | talus, rigid |", "|---|---|---|---|---|"]
    def point(name, k):
        v = F.get(name, {}).get("analysis", {}).get(k)
        return fmt_point(v) if v else "-"

    for k in ["P_h", "P_d", "C_s", "C_d"]:
        lines.append(f"| {k} (m) | {fmt_point(SEED_TABLE2['erodible'][k])} | {point('erodible', k)} | {fmt_point(SEED_TABLE2['rigid'][k])} | {point('rigid', k)} |")
    for k, label in [("apparent", "apparent friction Phi_a = H / L (P_h to P_d)"), ("equivalent", "equivalent friction Phi_e (C_s to C_d)")]:
        cells = []
        for name in CASES:
            v = F.get(name, {}).get("analysis", {}).get(f"{k}_friction")
            cells += [f"{SEED_TABLE2[name][k]:.3f}", f"{v:.3f}" if v is not None else "-"]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "### The run's other figures", "", "| seed figure | talus figure | agree? (within 20 %) |", "|---|---|---|"]
    e = F.get("erodible")
    if e:
        s, a = e["summary"], e["analysis"]
        p1, p2 = e["peak1"], e["peak2"]
        lines.append(f"| whole-mass mean speed, first peak 51.1 m/s at 5.2 s | {p1[1]:.1f} m/s at {p1[0]:.1f} s | {agree(p1[1], 51.1, 0.2)} |")
        if p2:
            lines.append(f"| second peak 50.2 m/s at 26.0 s | {p2[1]:.1f} m/s at {p2[0]:.1f} s | {agree(p2[1], 50.2, 0.2)} |")
        else:
            lines.append("| second peak 50.2 m/s at 26.0 s | none: the speed never fell 10 % below its first peak | no |")
        ms = e["main_sliding"]
        sliding = f"{ms:.0f} s" if ms is not None else f"still above 10 % of the peak at {e['duration']:.0f} s"
        lines.append(f"| main sliding about 60 s | {sliding} (whole-mass mean speed below 10 % of its peak for good) | {agree(ms, 60, 0.2)} |")
        dep = s.get("deposit", {}).get("surface_method", {})
        if dep:
            lines.append(f"| deposit thickness: max 55 m (field 31 m) | {dep['max_thickness_m']:.1f} m | {agree(dep['max_thickness_m'], 55, 0.2)} |")
            lines.append(f"| mean 10.8 m (field 10 m) | {dep['mean_thickness_m']:.1f} m (cells thicker than 2 m) | {agree(dep['mean_thickness_m'], 10.8, 0.2)} |")
        lines.append(f"| runout L_s 2,450 m (field 2,418 m), rear of the source to the distal edge | {a['runout_m']:.0f} m | {agree(a['runout_m'], 2450, 0.2)} |")
        lines.append(f"| deposit width 1,400 m (field 1,200 m) | {a['deposit']['width_m']:.0f} m | {agree(a['deposit']['width_m'], 1400, 0.2)} |")
        en = s.get("entrainment", {})
        bed = next((b for b in s["bodies"] if b["name"] == "colluvium"), None)
        if en and bed:
            frac = en["entrained_volume_m3"] / bed["particle_volume_m3"]
            lines.append(f"| the colluvium entrained entirely (3.7 million m3, porosity 0.46) | {100 * frac:.0f} % of the colluvium's solid volume "
                         f"({en['entrained_volume_m3'] / 1e6:.2f} of {bed['particle_volume_m3'] / 1e6:.2f} million m3; bulk {bed['region_volume_m3'] / 1e6:.2f}), "
                         f"amplification {en['volume_amplification']:.2f} | {'yes' if frac > 0.9 else 'no'} |")
        if "thrust" in e:
            th, sh = e["thrust"], e["shear"]
            lines.append(f"| first 17 s: thrust dominates, shear zero at first | thrust's impulse {e['impulse_ratio']:.1f} x shear's; peak thrust "
                         f"{float(th['thrust_N']) / 1e9:.2f} GN at {float(th['time']) - e['release']:.1f} s, peak shear {float(sh['shear_N']) / 1e9:.2f} GN "
                         f"at {float(sh['time']) - e['release']:.1f} s | {'yes' if e['impulse_ratio'] > 1 else 'no'} |")
            if e["late_ratio"] is not None:
                lines.append(f"| after the colluvium fails, thrust falls but stays slightly above shear | thrust / shear over 10-17 s: {e['late_ratio']:.2f} | "
                             f"{'yes' if 1 <= e['late_ratio'] <= 3 else 'no'} |")
            lo, hi, n = e["surface_range"] if e["surface_range"] else (0, 0, 0)
            surface = f"{e['surface']:.0f} deg (median of {n} rows while the source ploughs: {lo:.0f} to {hi:.0f} deg)" if e["surface"] is not None else "not measured"
            lines.append(f"| failure surface about 28 deg to the base (section through the apron) | {surface} | {agree(e['surface'], 28, 0.2)} |")
    r = F.get("rigid")
    if e and r:
        de = e["analysis"].get("equivalent_friction"), r["analysis"].get("equivalent_friction")
        if None not in de:
            lines.append(f"| entrainment raises Phi_e (0.563 against 0.496) | {de[0]:.3f} against {de[1]:.3f} | {'yes' if de[0] > de[1] else 'no'} |")
    for name, f in F.items():
        lines.append(f"| ({name}) wall time | {f['summary']['wall_seconds'] / 60:.0f} min, {f['summary']['particles']:,} spheres, "
                     f"{f['summary']['threads']} threads, {f['summary']['particle_steps_per_second']:.3g} sphere-steps/s | |")
    text = "\n".join(lines) + "\n"
    (results / "figures.md").write_text(text)
    print(text)
    return text


def splice_into_readme(text):
    """The README's tables between its markers are figures.md's."""
    readme = HERE / "README.md"
    start, end = "<!-- figures: written by run.py -->", "<!-- end figures -->"
    s = readme.read_text()
    a, b = s.index(start), s.index(end)
    readme.write_text(s[: a + len(start)] + "\n" + text + s[b:])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="store_true", help="run both cases first")
    ap.add_argument("--coarse", action="store_true", help="the demonstration scale (results_coarse/)")
    ap.add_argument("--talus", default=str(HERE.parent.parent / "build" / "apps" / "talus" / "talus"))
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    results = HERE / ("results_coarse" if args.coarse else "results")
    if args.run:
        for name, scenario in CASES.items():
            run_case(name, scenario, args.talus, args.threads, args.coarse, results)
    text = write_tables(results, "coarse demonstration (8 m source spheres, 7-9 m colluvium, 25 s of release)" if args.coarse
                        else "full (2.5 m source spheres, 2.0-3.2 m colluvium, 120 s of release)")
    if not args.coarse:
        splice_into_readme(text)


if __name__ == "__main__":
    main()
