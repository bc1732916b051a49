#!/usr/bin/env python3
"""Density scaling against the true masses on the examples' quasi-static stages (issue 21).

For each case the example's scenario is cut to its stages that only seek equilibrium, run once
as it is and once with `density_scaling = F` on those stages, and the two end states compared:
per stage the steps, how it ended, the unbalanced ratio and the displacements (stages.csv);
at the end each particle's displacement (final_particles.csv, matched by id), the bonds' normal
and shear forces (the last bonds frame, matched by their end particles' ids), and the wall time.

  python3 bench/density_scaling/compare.py --talus build/apps/talus/talus [--factor 3]
      [--threads 2] [--work /tmp/density_scaling] [--case retrogressive --case cidu]
      [--ratio 1e-5 --duration 30]   (a tighter equilibrium on the scaled stages, in both runs)

Writes work/<case>/{true,scaled}/ (the runs) and prints one Markdown table per case, which
bench/RESULTS.md quotes. Cases:
  retrogressive  examples/retrogressive/scenario.toml (4,059 disks): settle (6 s, face held,
                 unbonded) scaled, then the bond stage (0.3 s) at the true masses in both runs, so
                 the bonds made on the two settled packings can be compared
  cidu           examples/cidu/scenario.toml (674 balls, bonds and 200 anchors): seat and the
                 anchors at 100 and 85 %, each until the ratio is below 1e-3; the stages from
                 70 % on (where this coarse slab fails and slides) are dynamic and left out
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

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
from talus_frames import read_vtp_arrays  # noqa: E402

CASES = {
    # stages kept (in order), and which of them are scaled
    "retrogressive": {"dir": "examples/retrogressive", "scenario": "scenario.toml", "keep": ["settle", "bond"], "scaled": ["settle"]},
    "cidu": {"dir": "examples/cidu", "scenario": "scenario.toml", "keep": ["seat", "anchors 100 %", "anchors 85 %"],
             "scaled": ["seat", "anchors 100 %", "anchors 85 %"]},
}


def split_stages(text):
    """The scenario's text before its first [[stage]], and each [[stage]] block (up to the next
    table header)."""
    parts = re.split(r"(?m)^(?=\[)", text)
    head, stages, tail = [], [], []
    for p in parts:
        (stages if p.startswith("[[stage]]") else (tail if stages else head)).append(p)
    return "".join(head), stages, "".join(tail)


def stage_name(block):
    m = re.search(r'(?m)^name\s*=\s*"([^"]*)"', block)
    return m.group(1) if m else None


def variant(text, keep, scaled, factor, ratio=None, duration=None):
    head, stages, tail = split_stages(text)
    by_name = {stage_name(s): s for s in stages}
    missing = [k for k in keep if k not in by_name]
    if missing:
        raise SystemExit(f"stages {missing} not in the scenario (it has {list(by_name)})")
    out = []
    for name in keep:
        block = by_name[name]
        if name in scaled and ratio:
            block = re.sub(r'(?m)^ratio_below\s*=.*$', f"ratio_below = {ratio}", block)
        if name in scaled and duration:
            block = re.sub(r'(?m)^duration\s*=.*$', f'duration = "{duration} s"', block)
        if factor and name in scaled:
            block = re.sub(r'(?m)^(name\s*=\s*"[^"]*".*)$', lambda m: m.group(1) + f"\ndensity_scaling = {factor}", block, count=1)
        out.append(block if block.endswith("\n") else block + "\n")
    # frames only at the end: the comparison reads the last one
    head = re.sub(r'(?m)^every\s*=\s*"[^"]*"', 'every = "1000 s"', head, count=1)
    return head + "".join(out) + tail


def run(talus, scenario, out, threads):
    cmd = [talus, "run", str(scenario), "--out", str(out), "--overwrite", "--threads", str(threads), "--no-progress"]
    subprocess.run(cmd, check=True, cwd=scenario.parent, stdout=subprocess.DEVNULL)
    with open(out / "stages.csv") as f:
        stages = list(csv.DictReader(f))
    summary = json.loads((out / "summary.json").read_text())
    return stages, summary


def particles(out):
    """Ids (sorted), each particle's displacement from the first frame (t = 0) to the last, and
    whether it is free. final_particles.csv's x0 is the start of the last stage, not of the run."""
    files = sorted(out.glob("frame_*.vtp"))
    first, last = read_vtp_arrays(files[0]), read_vtp_arrays(files[-1])
    start = dict(zip(first["id"].tolist(), first["position"]))
    with open(out / "final_particles.csv") as f:
        fixed = {int(r["id"]): r["fixed"] != "0" for r in csv.DictReader(f)}
    ids = np.array(sorted(last["id"].tolist()))
    where = {int(i): k for k, i in enumerate(last["id"])}
    u = np.array([last["position"][where[int(i)]] - start[int(i)] for i in ids])
    free = np.array([not fixed[int(i)] for i in ids])
    return ids, u, free


def bonds(out):
    """The last bonds frame: {(id_i, id_j): (normal force, |shear force|)} of unbroken bonds."""
    files = sorted(out.glob("bonds_*.vtp"))
    if not files:
        return {}
    a = read_vtp_arrays(files[-1])
    frame = read_vtp_arrays(sorted(out.glob("frame_*.vtp"))[-1])
    # bond end points are particle positions: identify them through the frame's ids
    pos = {tuple(np.round(p, 9)): int(i) for p, i in zip(frame["position"], frame["id"])}
    ends = a["position"].reshape(-1, 2, 3)
    fn, fs = a["normal_force"], a["shear_force"]
    fs = np.linalg.norm(fs, axis=1) if fs.ndim > 1 else np.abs(fs)
    intact = a["state"] == 0 if "state" in a else np.ones(len(fn), bool)
    result = {}
    for k in np.nonzero(intact)[0]:
        i, j = (pos.get(tuple(np.round(e, 9))) for e in ends[k])
        if i is not None and j is not None:
            result[(min(i, j), max(i, j))] = (fn[k], fs[k])
    return result


def fmt(x, digits=3):
    if isinstance(x, str):
        return x
    if x == 0:
        return "0"
    return f"{x:.{digits}g}"


def compare(case, talus, factor, threads, work, ratio=None, duration=None):
    spec = CASES[case]
    src = ROOT / spec["dir"]
    dst = work / case
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("results*", "out*"))
    text = (src / spec["scenario"]).read_text()
    res = {}
    for label, f in (("true", 0), ("scaled", factor)):
        sc = dst / f"scenario_{label}.toml"
        sc.write_text(variant(text, spec["keep"], spec["scaled"], f, ratio, duration))
        res[label] = run(talus, sc, dst / label, threads)
    (st_t, su_t), (st_s, su_s) = res["true"], res["scaled"]
    lines = [f"**{case}** ({su_t['particles']:,} particles, {threads} thread(s), F = {factor} on {', '.join(spec['scaled'])}"
             + (f", ratio_below = {ratio}" if ratio else "") + (f", duration {duration} s" if duration else "") + ")", "",
             "| stage | steps true / scaled | ended by | ratio true / scaled | mean displacement [m] | max displacement [m] | bonds broken | anchors broken |",
             "|---|---|---|---|---|---|---|---|"]
    for a, b in zip(st_t, st_s):
        lines.append(f"| {a['name']} | {int(a['steps']):,} / {int(b['steps']):,} | {a['ended_by']} at {fmt(float(a['end_s']))} s / {b['ended_by']} at "
                     f"{fmt(float(b['end_s']))} s | {fmt(float(a['unbalanced_ratio']))} / {fmt(float(b['unbalanced_ratio']))} | "
                     f"{fmt(float(a['mean_displacement_m']))} / {fmt(float(b['mean_displacement_m']))} | {fmt(float(a['max_displacement_m']))} / "
                     f"{fmt(float(b['max_displacement_m']))} | {a['bonds_broken']} / {b['bonds_broken']} | {a['anchors_broken']} / {b['anchors_broken']} |")
    ids_t, u_t, free = particles(dst / "true")
    ids_s, u_s, _ = particles(dst / "scaled")
    if not np.array_equal(ids_t, ids_s):
        raise SystemExit(f"{case}: the two runs have different particles")
    du = np.linalg.norm(u_s - u_t, axis=1)[free]
    ut = np.linalg.norm(u_t, axis=1)[free]
    lines += ["", f"- Displacement of each free particle from the start, scaled against true: RMS difference {fmt(math.sqrt(np.mean(du**2)))} m "
              f"against an RMS displacement of {fmt(math.sqrt(np.mean(ut**2)))} m; median difference {fmt(float(np.median(du)))} m, "
              f"95th percentile {fmt(float(np.percentile(du, 95)))} m, largest {fmt(float(du.max()))} m."]
    b_t, b_s = bonds(dst / "true"), bonds(dst / "scaled")
    if b_t:
        common = sorted(set(b_t) & set(b_s))
        fn_t = np.array([b_t[k][0] for k in common])
        fn_s = np.array([b_s[k][0] for k in common])
        fs_t = np.array([b_t[k][1] for k in common])
        fs_s = np.array([b_s[k][1] for k in common])
        scale = math.sqrt(np.mean(fn_t**2))
        lines.append(f"- Intact bonds: {len(b_t):,} true, {len(b_s):,} scaled, {len(common):,} in both. Their normal force: RMS {fmt(scale)} N "
                     f"(true) and {fmt(math.sqrt(np.mean(fn_s**2)))} N (scaled), mean {fmt(float(fn_t.mean()))} / {fmt(float(fn_s.mean()))} N; "
                     f"per bond the RMS difference is {fmt(math.sqrt(np.mean((fn_s - fn_t)**2)) / scale)} of the RMS force. Shear force: "
                     f"RMS {fmt(math.sqrt(np.mean(fs_t**2)))} / {fmt(math.sqrt(np.mean(fs_s**2)))} N.")
    lines.append(f"- Steps {su_t['steps']:,} against {su_s['steps']:,} ({su_t['steps'] / su_s['steps']:.2f} x fewer); wall "
                 f"{su_t['wall_seconds']:.1f} s against {su_s['wall_seconds']:.1f} s ({su_t['wall_seconds'] / su_s['wall_seconds']:.2f} x less).")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--talus", default=str(ROOT / "build/apps/talus/talus"))
    ap.add_argument("--factor", type=float, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--work", default="/tmp/density_scaling")
    ap.add_argument("--case", action="append", choices=sorted(CASES))
    ap.add_argument("--ratio", type=float, help="ratio_below of the scaled stages (instead of the example's)")
    ap.add_argument("--duration", type=float, help="longest duration of the scaled stages [s] (instead of the example's)")
    args = ap.parse_args()
    work = pathlib.Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    factor = int(args.factor) if args.factor == int(args.factor) else args.factor
    for case in args.case or sorted(CASES):
        print(compare(case, str(pathlib.Path(args.talus).resolve()), factor, args.threads, work, args.ratio, args.duration), flush=True)
        print()


if __name__ == "__main__":
    main()
