#!/usr/bin/env python3
"""Summary of run_all.sh result lines: medians per (code, size, threads), ratios to the peers."""
import statistics
import sys
from collections import defaultdict

timing, physics = defaultdict(list), defaultdict(list)
for line in open(sys.argv[1]):
    if line.startswith("#") or "=" not in line:
        continue
    kv = dict(p.split("=", 1) for p in line.split() if "=" in p)
    key = (kv["code"], kv["size"], int(kv["threads"]))
    (physics if " physics " in line else timing)[key].append(kv)

def med(rows, k):
    vals = [float(r[k]) for r in rows if r.get(k) not in (None, "", "-")]
    return statistics.median(vals) if vals else float("nan")

print("== timing: first 2000 steps, whole process (median of runs) ==")
print("%-9s %-4s %-7s %5s %9s %12s %12s %10s %9s %12s %14s" % ("code", "size", "threads", "runs", "wall_s", "pstep/s", "loop pstep/s",
      "RSS MB", "B/part", "talus/LAMMPS", "talus/LIGGGHTS"))
for key in sorted(timing, key=lambda k: ("SML".index(k[1]), k[2], k[0] != "talus", k[0])):
    rows = timing[key]
    p = med(rows, "pstep_per_s")
    ratio = {}
    for peer in ("lammps", "liggghts"):
        pk = (peer, key[1], key[2])
        ratio[peer] = "%.2f" % (p / med(timing[pk], "pstep_per_s")) if key[0] == "talus" and pk in timing else ""
    print("%-9s %-4s %-7d %5d %9.2f %12.3g %12.3g %10.1f %9.0f %12s %14s" % (key[0], key[1], key[2], len(rows), med(rows, "wall_s"), p,
          med(rows, "loop_pstep_per_s"), med(rows, "peak_rss_mb"), med(rows, "bytes_per_particle"), ratio["lammps"], ratio["liggghts"]))
print("\n== physics: full protocol on S ==")
for key in sorted(physics):
    r = physics[key][0]
    print("%-9s threads=%d settled_height=%s runout_max=%s p99.9=%s p99=%s heap=%s collapse loop pstep/s=%s" % (key[0], key[2],
          r.get("settled_height_m"), r.get("runout_max"), r.get("runout_p999"), r.get("runout_p99"), r.get("height_max"),
          r.get("collapse_loop_pstep_per_s")))
