#!/usr/bin/env bash
# Runs the reference cases with two talus builds and compares their results bit for bit: the
# state checksum in summary.json and history.csv byte for byte. For restructurings, which must
# keep results (CONTRIBUTING: "compare checksums before and after").
# Usage: scripts/compare_results.sh BASE_TALUS NEW_TALUS [case ...]
#   cases: collapse_s1 collapse_s2 (column collapse S, the benchmark's physics protocol, 1 and 2
#   threads), default (the embedded scenario, 2 threads), retrogressive (the coarse example),
#   dip_slope_law (examples/dip_slope's terrain mesh for 15 s, its contacts under a contact-mode
#   slip-weakening law, 2 threads: the wall and pair passes' law paths).
# Exit code 0 when every case matches.
set -euo pipefail
base="${1:?usage: compare_results.sh BASE_TALUS NEW_TALUS [case ...]}"
new="${2:?usage: compare_results.sh BASE_TALUS NEW_TALUS [case ...]}"
shift 2
cases=("$@")
[[ ${#cases[@]} -gt 0 ]] || cases=(collapse_s1 collapse_s2 default retrogressive dip_slope_law)
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d /tmp/talus_compare.XXXXXX)"
trap 'rm -rf "$work"' EXIT
collapse() {  # the S column collapse scenario, settle then collapse (bench/column_collapse/run.sh physics)
  sed -e "s/@NY@/20/; s/@W@/0.440000000/g; s/@DURATION@/1.6/; s/@EVERY@/0.32/" "$root/bench/column_collapse/collapse.toml.in" > "$work/collapse.toml"
  echo "$work/collapse.toml"
}
dip_slope_law() {  # the dip slope example, shortened, with a contact-mode law on slab-terrain and slab-slab
  cp "$root"/examples/dip_slope/*.asc "$root"/examples/dip_slope/source.geojson "$work/"
  sed -e 's/^duration  = "90 s"/duration  = "15 s"/' -e 's/^friction = 0.2$/friction = "weak"/' "$root/examples/dip_slope/scenario.toml" > "$work/dip.toml"
  cat >> "$work/dip.toml" <<'TOML'
[[friction_law]]
name = "weak"
law  = "slip_weakening"
mode = "contact"
mu_s = 0.3
mu_d = 0.15
d_c  = 2
[[contact]]
groups   = ["slab", "slab"]
friction = "weak"
TOML
  echo "$work/dip.toml"
}
failed=0
for c in "${cases[@]}"; do
  case "$c" in
    collapse_s1) args=("$(collapse)" --threads 1) ;;
    collapse_s2) args=("$(collapse)" --threads 2) ;;
    default) args=(--threads 2) ;;
    retrogressive) args=("$root/examples/retrogressive/scenario.toml" --threads 2) ;;
    dip_slope_law) args=("$(dip_slope_law)" --threads 2) ;;
    *) echo "compare_results: unknown case $c" >&2; exit 2 ;;
  esac
  sums=()
  for side in base new; do
    exe="$base"; [[ $side == new ]] && exe="$new"
    out="$work/$c.$side"
    "$exe" -q run "${args[@]}" --no-progress --out "$out" > "$work/$c.$side.log" 2>&1 || { echo "$c: $side run failed:"; tail -3 "$work/$c.$side.log"; failed=1; continue 2; }
    sums+=("$(grep -o '"state_checksum": *"[0-9a-f]*"' "$out/summary.json" | grep -o '[0-9a-f]\{16\}')")
  done
  if [[ "${sums[0]}" == "${sums[1]}" ]] && cmp -s "$work/$c.base/history.csv" "$work/$c.new/history.csv"; then
    echo "$c: identical (state checksum ${sums[0]}, history.csv byte for byte)"
  else
    echo "$c: DIFFERENT (state checksum ${sums[0]} against ${sums[1]}; history.csv $(cmp "$work/$c.base/history.csv" "$work/$c.new/history.csv" 2>&1 | head -1))"
    failed=1
  fi
done
exit $failed
