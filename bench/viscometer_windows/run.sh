#!/usr/bin/env bash
# The DEM window per viscometer level against a converged reference over one whole loop
# (bench/RESULTS.md, "The window over a whole loop"): series 1, one test after 10 min of rest,
# density scale 100 (so that the reference costs minutes, not hours), one thread; every variant
# starts from the same settled packing (one settle cache entry: the variants differ only in
# [protocol.steady]). Not a test: about 30 min of one core here.
#   bench/viscometer_windows/run.sh [OUT_DIR] [THIXODEM]     (default build/viscometer_windows)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-build/viscometer_windows}
exe=${2:-build/app/thixodem}
mkdir -p "$out"
base=scenes/paper/viscometer-series1.toml
# name  min_angle_deg  window_angle_deg  rel_tol  max_window_s
variants=(
  "ref90    90 30 0.99 100"   # the reference: 90 deg at every speed, then the mean of a 30 deg window
  "a30      30 10 0.05 100"   # 30 deg before the steadiness test
  "d10cap3   5 10 0.05 3"     # the scenes' defaults
  "d10cap03  5 10 0.05 0.3"   # the validation report's cap
)
for v in "${variants[@]}"; do
  read -r name minang win tol maxw <<<"$v"
  sed -e "s/^rest_min = \[0, 5, 10\].*/rest_min = [10]/" -e "s/^name = .*/name = \"windows-$name\"/" \
      -e "s/^threads = 0 .*/threads = 1/" -e "s/^density_scale = 10 .*/density_scale = 100/" \
      -e "s/^min_angle_deg = .*/min_angle_deg = $minang/" -e "s/^window_angle_deg = .*/window_angle_deg = $win/" \
      -e "s/^rel_tol = .*/rel_tol = $tol/" -e "s/^max_window_s = .*/max_window_s = $maxw/" "$base" >"$out/$name.toml"
  grep -q "^density_scale = 100" "$out/$name.toml" && grep -q "^rest_min = \[10\]" "$out/$name.toml" ||
    { echo "run.sh: $base no longer has the lines this script edits" >&2; exit 1; }
  [[ -f $out/$name/summary.json ]] || "$exe" run "$out/$name.toml" -o "$out/$name" --threads 1 -q
done
/usr/bin/python3 bench/viscometer_windows/compare.py "$out"/ref90 "$out"/a30 "$out"/d10cap3 "$out"/d10cap03
