#!/usr/bin/env bash
# Peer side of the column-collapse benchmark: LAMMPS or LIGGGHTS from Debian packages.
# Usage: bench/column_collapse/peer.sh lammps|liggghts SIZE RANKS [physics]; prints one result line.
set -euo pipefail
py="${PY:-/usr/bin/python3}"  # Debian python with python3-numpy
here="$(cd "$(dirname "$0")" && pwd)"
code="${1:?}"; size="${2:?}"; ranks="${3:?}"; mode="${4:-timing}"
work="${WORK:-$here/work}/${code}_${size}_np${ranks}_${mode}_$$"
mkdir -p "$work"; cd "$work"
geom=$("$py" "$here/tools/gen.py" "$size" data.txt)
get() { sed -n 's/.*\b'"$1"'=\([^ ]*\).*/\1/p' <<< "$geom"; }
n=$(get N); l0=$(get L0); w=$(get W); xm=$(get XMAX)
if [[ "$mode" == physics ]]; then ns=4000; nr=16000; else ns=2000; nr=0; fi
pre=""; [[ "$ranks" -gt 1 ]] && pre="mpirun --allow-run-as-root --oversubscribe --bind-to none -np $ranks"
exe=lmp; [[ "$code" == liggghts ]] && exe=liggghts
/usr/bin/time -v -o time.txt $pre $exe -in "$here/peers/$code/in.collapse" -log none -var data data.txt -var L0 "$l0" -var W "$w" \
  -var XMAX "$xm" -var nsettle $ns -var nrun $nr -var out final.dump > log.txt 2>&1
wall=$(awk -F': ' '/Elapsed \(wall clock\)/{n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' time.txt)
rss=$(awk -F': ' '/Maximum resident set size/{print $2}' time.txt)
loops=$(sed -n 's/Loop time of \([0-9.eE+-]*\) on [0-9]* procs for \([0-9]*\) steps.*/\1 \2/p' log.txt)
if [[ "$mode" == physics ]]; then
  coll=$(awk -v n="$n" '$2 == 16000 {printf "%.3g", n*$2/$1}' <<< "$loops")  # the collapse run (16000 steps)
  settled=$("$py" "$here/tools/runout.py" final.dump.settle "$l0")
  final=$("$py" "$here/tools/runout.py" final.dump "$l0")
  hs=$(sed -n 's/.*height_max=\([^ ]*\).*/\1/p' <<< "$settled")
  echo "code=$code size=$size threads=$ranks physics settled_height_m=$hs collapse_loop_pstep_per_s=$coll $final"
else
  loop=$(head -n 1 <<< "$loops" | awk -v n="$n" '{printf "%.3g", n*$2/$1}')
  "$py" -c "import sys; n,w,r=int(sys.argv[1]),float(sys.argv[2]),int(sys.argv[3]); print('code=%s size=%s threads=%s N=%d steps=2000 wall_s=%.2f pstep_per_s=%.3g loop_pstep_per_s=%s peak_rss_mb=%.1f bytes_per_particle=%.0f' % (sys.argv[4], sys.argv[5], sys.argv[6], n, w, n*2000/w, sys.argv[7], r/1024, r*1024/n))" "$n" "$wall" "$rss" "$code" "$size" "$ranks" "$loop"
fi
[[ -n "${KEEP:-}" ]] || rm -rf "$work"
