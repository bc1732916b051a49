#!/usr/bin/env bash
# talus against DualSPHysics on the SPH dam break, side by side: for each repetition, size and
# thread count, talus then the peer (A B A B), so that the shared machine's noise hits both
# alike; the summary gives each code's median rate and the median of the per-pair ratios.
# Usage: DSPH=/path/to/DualSPHysics bench/sph_dam_break/compare.sh   (env: REPS=3 SIZES="012 0085"
#        THREADS="1 2" OUT=dir; DSPH_SOLVER, DSPH_GENCASE as peer.sh; TALUS as run.sh)
set -euo pipefail
py="${PY:-/usr/bin/python3}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
reps="${REPS:-3}"; sizes="${SIZES:-012 0085}"; threads_list="${THREADS:-1 2}"
out="${OUT:-$here/results}"; mkdir -p "$out"
stamp=$(date -u +%Y%m%dT%H%M%SZ)
log="$out/dambreak_$stamp.txt"
{
  echo "# date=$(date -u) machine='$(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(uname -r)' commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo none)"
  echo "# talus=$("${TALUS:-$root/build/apps/talus/talus}" info | head -n 1)"
} | tee "$log"
for size in $sizes; do
  for rep in $(seq 1 "$reps"); do
    for threads in $threads_list; do
      "$here/run.sh" "$size" "$threads" | tee -a "$log"
      "$here/peer.sh" "$size" "$threads" | tee -a "$log"
    done
  done
done
"$py" - "$log" <<'PY' | tee "$out/dambreak_summary_$stamp.txt"
import statistics, sys
rows = [dict(kv.split("=", 1) for kv in line.split()) for line in open(sys.argv[1]) if line.startswith("code=")]
keys = sorted({(r["dp"], r["threads"]) for r in rows})
print("| dp | threads | talus N (water) | peer N (water) | talus pstep/s | peer pstep/s | talus / peer | per-pair range | talus / peer per water particle | talus B/particle | peer B/particle |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for dp, th in keys:
    sel = [r for r in rows if r["dp"] == dp and r["threads"] == th]
    t = [r for r in sel if r["code"] == "talus"]; p = [r for r in sel if r["code"] == "dualsphysics"]
    pairs = list(zip(t, p))
    ratio = [float(a["pstep_per_s"]) / float(b["pstep_per_s"]) for a, b in pairs]
    water = [float(a["water_pstep_per_s"]) / float(b["water_pstep_per_s"]) for a, b in pairs if float(b["water_pstep_per_s"]) > 0]
    med = lambda rs, k: statistics.median(float(r[k]) for r in rs)
    print(f"| 0.{dp} | {th} | {t[0]['N']} ({t[0]['water']}) | {p[0]['N']} ({p[0]['water']}) | {med(t, 'pstep_per_s'):.3g} | {med(p, 'pstep_per_s'):.3g} | "
          f"{statistics.median(ratio):.2f} | {min(ratio):.2f}-{max(ratio):.2f} | {statistics.median(water) if water else float('nan'):.2f} | "
          f"{med(t, 'bytes_per_particle'):.0f} | {med(p, 'bytes_per_particle'):.0f} |")
PY
