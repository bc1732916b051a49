#!/usr/bin/env bash
# Runs the reference cases with two talus builds and compares their results bit for bit: the
# state checksum in summary.json and history.csv byte for byte. For restructurings, which must
# keep results (CONTRIBUTING: "compare checksums before and after").
# Usage: scripts/compare_results.sh BASE_TALUS NEW_TALUS [case ...]
#   cases: collapse_s1 collapse_s2 (column collapse S, the benchmark's physics protocol, 1 and 2
#   threads), default (the embedded scenario, 2 threads), retrogressive (the coarse example).
# Exit code 0 when every case matches.
set -euo pipefail
base="${1:?usage: compare_results.sh BASE_TALUS NEW_TALUS [case ...]}"
new="${2:?usage: compare_results.sh BASE_TALUS NEW_TALUS [case ...]}"
shift 2
cases=("$@")
[[ ${#cases[@]} -gt 0 ]] || cases=(collapse_s1 collapse_s2 default retrogressive)
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d /tmp/talus_compare.XXXXXX)"
trap 'rm -rf "$work"' EXIT
collapse() {  # the S column collapse scenario, settle then collapse (bench/column_collapse/run.sh physics)
  sed -e "s/@NY@/20/; s/@W@/0.440000000/g; s/@DURATION@/1.6/; s/@EVERY@/0.32/" "$root/bench/column_collapse/collapse.toml.in" > "$work/collapse.toml"
  echo "$work/collapse.toml"
}
failed=0
for c in "${cases[@]}"; do
  case "$c" in
    collapse_s1) args=("$(collapse)" --threads 1) ;;
    collapse_s2) args=("$(collapse)" --threads 2) ;;
    default) args=(--threads 2) ;;
    retrogressive) args=("$root/examples/retrogressive/scenario.toml" --threads 2) ;;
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
