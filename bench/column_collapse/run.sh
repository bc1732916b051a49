#!/usr/bin/env bash
# talus side of the DEM column-collapse benchmark (problem: README.md in this folder).
# Usage: bench/column_collapse/run.sh SIZE THREADS [physics]     SIZE = S | M | L
#   timing (default): the first 2000 steps (gate closed), whole-process wall time and peak RSS.
#   physics: the full protocol (4000 settle steps, gate removed, 16000 collapse steps), with
#            the settled height, runout percentiles and the collapse-phase loop rate.
# Builds nothing: runs $TALUS (default: build/apps/talus/talus) from the project root.
# Prints one result line: key=value pairs.
set -euo pipefail
py="${PY:-/usr/bin/python3}"  # Debian python with python3-numpy
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
size="${1:?usage: run.sh S|M|L THREADS [physics]}"
threads="${2:?usage: run.sh S|M|L THREADS [physics]}"
mode="${3:-timing}"
talus="${TALUS:-$root/build/apps/talus/talus}"
[[ -x "$talus" ]] || { echo "run.sh: no talus at $talus (build first, or set TALUS)" >&2; exit 1; }
case "$size" in S) ny=20 ;; M) ny=100 ;; L) ny=400 ;; *) echo "run.sh: SIZE must be S, M or L" >&2; exit 1 ;; esac
w=$("$py" -c "print('%.9f' % ($ny * 0.022))")
n=$((16 * ny * 32))
work="${WORK:-$root/bench/column_collapse/work}/${size}_t${threads}_${mode}_$$"
mkdir -p "$work"
scenario() {  # scenario DURATION EVERY > file
  sed -e "s/@NY@/$ny/; s/@W@/$w/g; s/@DURATION@/$1/; s/@EVERY@/$2/" "$here/collapse.toml.in"
}
field() { "$py" -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

if [[ "$mode" == timing ]]; then
  scenario 0.16 0.16 > "$work/scenario.toml"
  /usr/bin/time -v -o "$work/time.txt" "$talus" -q run "$work/scenario.toml" --threads "$threads" --out "$work/out" --no-progress
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/{n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' "$work/time.txt")
  rss=$(awk -F': ' '/Maximum resident set size/{print $2}' "$work/time.txt")
  loop=$(field "$work/out/summary.json" particle_steps_per_second)
  "$py" -c "import sys; n,w,r,l=int(sys.argv[1]),float(sys.argv[2]),int(sys.argv[3]),float(sys.argv[4]); print('code=talus size=%s threads=%s N=%d steps=2000 wall_s=%.2f pstep_per_s=%.3g loop_pstep_per_s=%.3g peak_rss_mb=%.1f bytes_per_particle=%.0f' % (sys.argv[5], sys.argv[6], n, w, n*2000/w, l, r/1024, r*1024/n))" "$n" "$wall" "$rss" "$loop" "$size" "$threads"
else
  # Phase 1 (settle, gate in place) stops at 0.32 s with a checkpoint; phase 2 resumes from it,
  # so the collapse-phase loop rate is measured on its own.
  scenario 1.6 0.32 > "$work/scenario.toml"
  "$talus" -q run "$work/scenario.toml" --threads "$threads" --out "$work/out" --no-progress --stop-at 0.32
  awk -F, 'NR>1{print $1, $2, $3, $4}' "$work/out/final_particles.csv" > "$work/settled.txt"
  "$talus" -q run --resume "$work/out" --threads "$threads" --no-progress
  awk -F, 'NR>1{print $1, $2, $3, $4}' "$work/out/final_particles.csv" > "$work/final.txt"
  settled=$("$py" "$here/tools/runout.py" "$work/settled.txt" 0.352)
  final=$("$py" "$here/tools/runout.py" "$work/final.txt" 0.352)
  collapse=$(field "$work/out/summary.json" particle_steps_per_second)
  hs=$(sed -n 's/.*height_max=\([^ ]*\).*/\1/p' <<< "$settled")
  echo "code=talus size=$size threads=$threads physics settled_height_m=$hs collapse_loop_pstep_per_s=$collapse $final"
fi
[[ -n "${KEEP:-}" ]] || rm -rf "$work"
