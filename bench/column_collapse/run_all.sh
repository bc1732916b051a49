#!/usr/bin/env bash
# The whole column-collapse comparison: talus, LAMMPS and LIGGGHTS alternated (A B C A B C)
# so that machine noise hits all codes alike; medians in the summary.
# Usage: bench/column_collapse/run_all.sh   (env: REPS=3 SIZES="S M L" PHYSICS=1 OUT=bench/column_collapse/results)
set -euo pipefail
py="${PY:-/usr/bin/python3}"  # Debian python with python3-numpy
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
reps="${REPS:-3}"; sizes="${SIZES:-S M L}"; physics="${PHYSICS:-1}"
out="${OUT:-$here/results}"; mkdir -p "$out"
stamp=$(date -u +%Y%m%dT%H%M%SZ)
log="$out/runs_$stamp.txt"
{
  echo "# date=$(date -u) machine='$(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(uname -r)' commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo none)"
  dpkg-query -W -f='# ${Package} ${Version}\n' lammps liggghts 2>/dev/null || true
} | tee "$log"
for size in $sizes; do
  r=$reps; [[ "$size" == L ]] && r=1
  for rep in $(seq 1 "$r"); do
    for threads in 1 2; do
      "$here/run.sh" "$size" "$threads" | tee -a "$log"
      "$here/peer.sh" lammps "$size" "$threads" | tee -a "$log"
      "$here/peer.sh" liggghts "$size" "$threads" | tee -a "$log"
    done
  done
done
if [[ "$physics" == 1 ]]; then
  for threads in 1 2; do
    "$here/run.sh" S "$threads" physics | tee -a "$log"
    "$here/peer.sh" lammps S "$threads" physics | tee -a "$log"
  done
  "$here/peer.sh" liggghts S 2 physics | tee -a "$log"
fi
"$py" "$here/tools/summarize.py" "$log" | tee "$out/summary_$stamp.txt"
