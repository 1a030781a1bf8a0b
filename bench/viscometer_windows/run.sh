#!/usr/bin/env bash
# The DEM window per viscometer level against a converged reference over one whole loop
# (bench/RESULTS.md, "The window over a whole loop" and "The standard-error test and the DEM's
# slowest speed"): series 1, one test after 10 min of rest, density scale 100 (so that the
# references cost minutes, not hours), one thread; every variant starts from the same settled
# packing (one settle cache entry: the variants differ only in [protocol.steady] and
# [protocol] dem_min_rpm). Not a test: about an hour of one core here for all variants.
#   [THREADS=N] bench/viscometer_windows/run.sh [OUT_DIR] [THIXODEM] [VARIANT...]   (default build/viscometer_windows, all)
# bench/RESULTS.md ran sem05 with THREADS=2, and fullnf again with THREADS=2 into another OUT_DIR
# (fullnf2: a second trajectory of the same protocol); then, per level against a reference:
#   /usr/bin/python3 bench/viscometer_windows/levels.py [--replay 0.05] OUT/fullnf OUT/...
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-build/viscometer_windows}
exe=${2:-build/app/thixodem}
shift $(( $# > 2 ? 2 : $# ))
mkdir -p "$out"
base=scenes/paper/viscometer-series1.toml
# name  test  min_angle_deg  window_angle_deg  batch_angle_deg  min_batches  rel_tol  max_window_s  dem_min_rpm
variants=(
  "ref90    drift 90 30 10 10 0.99 100 0"   # the first reference: 90 deg at every speed, then the mean of a 30 deg window
  "a30      drift 30 10 10 10 0.05 100 0"   # 30 deg before the drift test
  "d10cap3  drift  5 10 10 10 0.05 3   0"   # the scenes' former defaults
  "d10cap03 drift  5 10 10 10 0.05 0.3 0"   # the validation report's former cap
  "ref90f   drift 90 30 10 10 0.99 100 10"  # ref90 with every level turned at 10 rpm in the DEM
  "full     sem   30 10 10 10 1e-6 1000 10" # every level turned by its whole physical rotation (30 s x its speed) at 10 rpm
  "fullnf   sem   30 10 10 10 1e-6 1000 0"  # the same at every level's own speed: the real protocol (40 min of one core)
  "sem05    sem   30 10 10 10 0.05 1000 0"  # the sem test at 5 %, every level at its own speed
)
want=("$@")
for v in "${variants[@]}"; do
  read -r name test minang win batch minb tol maxw floor <<<"$v"
  if (( ${#want[@]} )) && [[ ! " ${want[*]} " == *" $name "* ]]; then continue; fi
  sed -e "s/^rest_min = \[0, 5, 10\].*/rest_min = [10]/" -e "s/^name = .*/name = \"windows-$name\"/" \
      -e "s/^threads = 0 .*/threads = 1/" -e "s/^density_scale = 10 .*/density_scale = 100/" \
      -e "/^test = \"\(drift\|sem\)\"/d" -e "/^batch_angle_deg = /d" -e "/^min_batches = /d" -e "/^dem_min_rpm = /d" \
      -e "s/^\[protocol.steady\].*/[protocol.steady]\ntest = \"$test\"\nbatch_angle_deg = $batch\nmin_batches = $minb/" \
      -e "s/^level_duration_s = \(.*\)/level_duration_s = \1\ndem_min_rpm = $floor/" \
      -e "s/^min_angle_deg = .*/min_angle_deg = $minang/" -e "s/^window_angle_deg = .*/window_angle_deg = $win/" \
      -e "s/^rel_tol = .*/rel_tol = $tol/" -e "s/^max_window_s = .*/max_window_s = $maxw/" "$base" >"$out/$name.toml"
  grep -q "^density_scale = 100" "$out/$name.toml" && grep -q "^rest_min = \[10\]" "$out/$name.toml" &&
    grep -q "^dem_min_rpm = $floor" "$out/$name.toml" ||
    { echo "run.sh: $base no longer has the lines this script edits" >&2; exit 1; }
  [[ -f $out/$name/summary.json ]] || "$exe" run "$out/$name.toml" -o "$out/$name" --threads "${THREADS:-1}" -q
done
/usr/bin/python3 bench/viscometer_windows/compare.py "$out"/fullnf "$out"/ref90 "$out"/a30 "$out"/d10cap3 "$out"/d10cap03
