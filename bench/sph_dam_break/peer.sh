#!/usr/bin/env bash
# Peer side of the SPH dam-break benchmark: DualSPHysics' CPU solver on its own 01_DamBreak
# case, dp and TimeMax changed as ../../../shared/bench/sph-dam-break.md says. Builds nothing
# and ships nothing of DualSPHysics: it runs a build you made outside the project (README.md).
# Usage: DSPH=/path/to/DualSPHysics bench/sph_dam_break/peer.sh DP THREADS    DP = 012 | 0085
#   DSPH: the peer's checkout, with the CPU solver built in bin/linux/ (DSPH_SOLVER overrides
#   the binary) and a GenCase able to make the case (DSPH_GENCASE; default bin/linux/GenCase_linux64).
# Prints one result line of key=value pairs, as run.sh does: wall_s is the solver's own
# "Simulation Runtime" (its time-stepping loop, as talus' wall_seconds is its loop's).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dp="${1:?usage: peer.sh 012|0085 THREADS}"; threads="${2:?usage: peer.sh 012|0085 THREADS}"
dsph="${DSPH:?set DSPH to the DualSPHysics checkout}"
solver="${DSPH_SOLVER:-$(ls "$dsph"/bin/linux/DualSPHysics5*CPU_linux64 2>/dev/null | head -n 1)}"
gencase="${DSPH_GENCASE:-$dsph/bin/linux/GenCase_linux64}"
[[ -x "$solver" ]] || { echo "peer.sh: no DualSPHysics CPU solver (set DSPH_SOLVER)" >&2; exit 1; }
[[ -x "$gencase" ]] || { echo "peer.sh: no GenCase at $gencase (set DSPH_GENCASE)" >&2; exit 1; }
case "$dp" in
  012) dx=0.012; tmax=0.01 ;;
  0085) dx=0.0085; tmax=0.005 ;;
  *) echo "peer.sh: DP must be 012 or 0085" >&2; exit 1 ;;
esac
work="${WORK:-$here/work}/dsph_${dp}_t${threads}_$$"
mkdir -p "$work"
sed -e "s/<definition dp=\"[0-9.]*\"/<definition dp=\"$dx\"/" \
    -e "s/key=\"TimeMax\" value=\"[0-9.]*\"/key=\"TimeMax\" value=\"$tmax\"/" \
    "$dsph/examples/main/01_DamBreak/CaseDambreak_Def.xml" > "$work/CaseDambreak_Def.xml"
(cd "$work" && "$gencase" CaseDambreak_Def case/CaseDambreak -save:all > gencase.log 2>&1)
export OMP_NUM_THREADS="$threads" LD_LIBRARY_PATH="$(dirname "$solver")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
/usr/bin/time -v -o "$work/time.txt" "$solver" "$work/case/CaseDambreak" "$work/run" -cpu -ompthreads:"$threads" > "$work/solver.log" 2>&1
get() { grep -m1 "$1" "$work/run/Run.out" | sed -e 's/.*: *//' -e 's/ sec\.//' -e 's/,//g' | tr -d '[:space:]'; }
n=$(get '^Particles of simulation (initial)'); steps=$(get '^Steps of simulation'); wall=$(get '^Simulation Runtime')
rss=$(awk -F': ' '/Maximum resident set size/{print $2}' "$work/time.txt")
fluid=$(sed -n 's/.*fluid=\([0-9]*\)).*/\1/p' "$work/case/CaseDambreak.out" | head -n 1)
awk -v n="$n" -v s="$steps" -v t="$wall" -v r="$rss" -v dp="$dp" -v th="$threads" -v f="${fluid:-0}" 'BEGIN{
  printf "code=dualsphysics dp=%s threads=%s N=%d water=%d boundary=%d steps=%d wall_s=%.2f pstep_per_s=%.3g water_pstep_per_s=%.3g peak_rss_mb=%.1f bytes_per_particle=%.0f\n",
    dp, th, n, f, n - f, s, t, n*s/t, f*s/t, r/1024, r*1024/n }'
[[ -n "${KEEP:-}" ]] || rm -rf "$work"
