#!/usr/bin/env bash
# What a friction law costs (issue 5: less than 10 % of a step): the column collapse of size S
# run three ways, alternated A B C A B C: constant friction 0.5, the Yigong law (seed Eq. 8,
# with mu_p = 0.5 so that the flow stays comparable) in particle mode (once per particle per
# step), and the same law in contact mode (once per touching contact that could slide).
# LAW_KEYS replaces the law's keys, e.g. LAW_KEYS=$'law = "mizoguchi"\nmu_p = 0.5' for Eqs. 6 + 7.
# The collapse phase (16,000 steps after the gate opens) is timed on its own, as in run.sh physics:
# its loop rate (wall clock) and the process's user CPU time, which other tenants of a shared
# machine disturb less than the wall clock.
# Usage: bench/column_collapse/friction_cost.sh   (env: REPS=3 THREADS="1 2" OUT=bench/column_collapse/results)
set -euo pipefail
py="${PY:-/usr/bin/python3}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
reps="${REPS:-3}"; thread_counts="${THREADS:-1 2}"
talus="${TALUS:-$root/build/apps/talus/talus}"
out="${OUT:-$here/results}"; mkdir -p "$out"
log="$out/friction_cost_$(date -u +%Y%m%dT%H%M%SZ).txt"
work="${WORK:-$root/bench/column_collapse/work}/friction_$$"
mkdir -p "$work"
ny=20; w=$("$py" -c "print('%.9f' % ($ny * 0.022))")
base() { sed -e "s/@NY@/$ny/; s/@W@/$w/g; s/@DURATION@/1.6/; s/@EVERY@/0.32/" "$here/collapse.toml.in"; }
law() {  # law MODE: the law on every pair the column takes part in
  echo "[[friction_law]]"
  echo "name = \"weakening\""
  echo "${LAW_KEYS:-law = \"yigong\"
mu_p = 0.5}"
  echo "mode = \"$1\""
  for g in column floor back side_y0 side_yW end gate; do
    printf '[[contact]]\ngroups = ["column", "%s"]\nfriction = "weakening"\n' "$g"
  done
}
base > "$work/constant.toml"
{ base; law particle; } > "$work/particle.toml"
{ base; law contact; } > "$work/contact.toml"
echo "# date=$(date -u) machine='$(nproc) cores, $(uname -r)' commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo none)" | tee "$log"
for rep in $(seq 1 "$reps"); do
  for threads in $thread_counts; do
    for variant in constant particle contact; do
      dir="$work/${variant}_$threads"
      rm -rf "$dir"
      "$talus" -q run "$work/$variant.toml" --threads "$threads" --out "$dir" --no-progress --stop-at 0.32
      /usr/bin/time -f "%U" -o "$dir/cpu.txt" "$talus" -q run --resume "$dir" --threads "$threads" --no-progress
      rate=$("$py" -c "import json,sys; print(json.load(open(sys.argv[1]))['particle_steps_per_second'])" "$dir/summary.json")
      echo "variant=$variant threads=$threads rep=$rep collapse_loop_pstep_per_s=$rate user_cpu_s=$(tail -1 "$dir/cpu.txt")" | tee -a "$log"
    done
  done
done
"$py" - "$log" <<'PY' | tee -a "$log"
import re, statistics, sys
rates, cpu = {}, {}
for line in open(sys.argv[1]):
    m = re.match(r"variant=(\w+) threads=(\d+) rep=\d+ collapse_loop_pstep_per_s=([\d.e+]+) user_cpu_s=([\d.]+)", line)
    if m:
        rates.setdefault((m[1], int(m[2])), []).append(float(m[3]))
        cpu.setdefault((m[1], int(m[2])), []).append(float(m[4]))
for threads in sorted({t for _, t in rates}):
    const, const_cpu = statistics.median(rates[("constant", threads)]), statistics.median(cpu[("constant", threads)])
    for variant in ("particle", "contact"):
        law, law_cpu = statistics.median(rates[(variant, threads)]), statistics.median(cpu[(variant, threads)])
        print(f"# threads={threads} {variant}: loop {law:.4g} vs {const:.4g} pstep/s (+{100 * (const / law - 1):.1f} % per step), "
              f"user CPU {law_cpu:.2f} vs {const_cpu:.2f} s (+{100 * (law_cpu / const_cpu - 1):.1f} %)")
PY
[[ -n "${KEEP:-}" ]] || rm -rf "$work"
