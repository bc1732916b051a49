#!/usr/bin/env bash
# Two talus builds against LAMMPS on the column-collapse timing case, side by side: for each
# repetition and thread count, BASE, NEW and LAMMPS run one after the other (A B C A B C), so
# that the shared machine's noise hits all three alike; the summary gives each build's median
# rate and its median ratio to the LAMMPS run beside it. For restructurings, which must not make
# talus slower than before ("talus/LAMMPS not lower").
# Usage: bench/column_collapse/compare_builds.sh BASE_TALUS NEW_TALUS   (env: REPS=5 SIZES="S M")
set -euo pipefail
py="${PY:-/usr/bin/python3}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
base="${1:?usage: compare_builds.sh BASE_TALUS NEW_TALUS}"; new="${2:?usage: compare_builds.sh BASE_TALUS NEW_TALUS}"
reps="${REPS:-5}"; sizes="${SIZES:-S M}"
out="${OUT:-$here/results}"; mkdir -p "$out"
stamp=$(date -u +%Y%m%dT%H%M%SZ)
log="$out/builds_$stamp.txt"
{
  echo "# date=$(date -u) machine='$(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(uname -r)' commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo none)"
  echo "# base=$("$base" info | head -n 1)"
  echo "# new=$("$new" info | head -n 1)"
  dpkg-query -W -f='# ${Package} ${Version}\n' lammps 2>/dev/null || true
} | tee "$log"
for size in $sizes; do
  for rep in $(seq 1 "$reps"); do
    for threads in 1 2; do
      TALUS="$base" "$here/run.sh" "$size" "$threads" | sed 's/^code=talus/code=base/' | tee -a "$log"
      TALUS="$new" "$here/run.sh" "$size" "$threads" | sed 's/^code=talus/code=new/' | tee -a "$log"
      "$here/peer.sh" lammps "$size" "$threads" | tee -a "$log"
    done
  done
done
"$py" - "$log" <<'PY' | tee "$out/builds_summary_$stamp.txt"
import re, statistics, sys
rows = [dict(kv.split("=", 1) for kv in line.split()) for line in open(sys.argv[1]) if line.startswith("code=")]
keys = sorted({(r["size"], r["threads"]) for r in rows}, key=lambda k: ("SML".index(k[0]), k[1]))
print("| size | threads | base pstep/s | new pstep/s | new / base | base / LAMMPS | new / LAMMPS |")
print("|---|---|---|---|---|---|---|")
for size, threads in keys:
    sel = [r for r in rows if r["size"] == size and r["threads"] == threads]
    by = lambda code: [float(r["pstep_per_s"]) for r in sel if r["code"] == code]
    b, n, l = by("base"), by("new"), by("lammps")
    k = min(len(b), len(n), len(l))
    ratio = lambda x, y: statistics.median(x[i] / y[i] for i in range(k))  # each against the run beside it
    print(f"| {size} | {threads} | {statistics.median(b):.3g} | {statistics.median(n):.3g} | {ratio(n, b):.3f} | {ratio(b, l):.2f} | {ratio(n, l):.2f} |")
PY
