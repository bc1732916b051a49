#!/usr/bin/env bash
# talus side of the SPH dam-break benchmark (README.md in this folder).
# Usage: bench/sph_dam_break/run.sh DP THREADS      DP = 012 (dp = 0.012 m) | 0085 (0.0085 m)
# Builds nothing: runs $TALUS (default: build/apps/talus/talus). Prints one result line of
# key=value pairs: particles (material and boundary), steps, the loop's wall time (summary.json),
# particle-steps per second counting all particles (N, as the peer counts them) and counting
# the water only, and peak RSS per particle.
set -euo pipefail
py="${PY:-/usr/bin/python3}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
dp="${1:?usage: run.sh 012|0085 THREADS}"; threads="${2:?usage: run.sh 012|0085 THREADS}"
talus="${TALUS:-$root/build/apps/talus/talus}"
[[ -x "$talus" ]] || { echo "run.sh: no talus at $talus (build first, or set TALUS)" >&2; exit 1; }
# The peer's sound speeds (cs0 = 20 sqrt(g hswl) with its fluid heights) and run lengths.
case "$dp" in
  012) dx=0.012; c0=33.61; duration=0.01 ;;
  0085) dx=0.0085; c0=33.675; duration=0.005 ;;
  *) echo "run.sh: DP must be 012 or 0085" >&2; exit 1 ;;
esac
work="${WORK:-$here/work}/talus_${dp}_t${threads}_$$"
mkdir -p "$work"
"$py" "$here/make_geometry.py" "$work"
sed -e "s/@DX@/$dx/; s/@C0@/$c0/; s/@DURATION@/$duration/" "$here/dambreak.toml.in" > "$work/dambreak.toml"
/usr/bin/time -v -o "$work/time.txt" "$talus" -q run "$work/dambreak.toml" --threads "$threads" --out "$work/out" --no-progress
"$py" - "$work" "$dp" "$threads" <<'PY'
import json, re, sys
work, dp, threads = sys.argv[1:4]
s = json.load(open(f"{work}/out/summary.json"))
rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(f"{work}/time.txt").read()).group(1))
water, boundary = s["particles"], s["sph"]["boundary_particles"]
n = water + boundary
steps, wall = s["steps"], s["wall_seconds"]
print(f"code=talus dp={dp} threads={threads} N={n} water={water} boundary={boundary} steps={steps} wall_s={wall:.2f} "
      f"pstep_per_s={n * steps / wall:.3g} water_pstep_per_s={water * steps / wall:.3g} peak_rss_mb={rss_kb / 1024:.1f} "
      f"bytes_per_particle={rss_kb * 1024 / n:.0f}")
PY
[[ -n "${KEEP:-}" ]] || rm -rf "$work"
