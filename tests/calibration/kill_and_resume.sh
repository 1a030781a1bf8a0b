#!/usr/bin/env bash
# A calibration killed with SIGKILL (one process; then, with mpirun, one of two ranks) and run
# again in the same directory runs exactly the runs that had not finished — the cache holds one
# file per finished run, so after the kill it holds F of the N runs, and the rerun must execute
# N − F — and ends with the same evaluations.csv as an uninterrupted calibration.
# The load: the dem evaluator on the settling scene cut to 0.02 s, 4 conditions, 3 points.
# Usage: kill_and_resume.sh THIXODEM SETTLE_SCENE WORKDIR MPIRUN WITH_MPI(0|1)
set -u
exe=$1 scene=$2 work=$3 mpirun=$4 with_mpi=$5
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work" || exit 1
sed -E 's/^duration_s = [0-9.]+/duration_s = 0.02/; s/^threads = 0/threads = 1/' "$scene" > "$work/settle.toml"
{
  echo 'base_scene = "settle.toml"'; echo 'evaluator = "dem"'
  echo '[[free]]'; echo 'key = "contact.wall.friction"'; echo 'mode = "absolute"'; echo 'lower = 0.1'; echo 'upper = 0.6'; echo 'start = 0.3'
  for f in 0.2 0.3 0.4 0.5; do echo '[[condition]]'; echo "name = \"friction $f\""; echo "set = { \"contact.particle.friction\" = $f }"; done
  echo '[[target]]'; echo 'condition = "friction 0.2"'; echo 'observable = "kinetic_J"'; echo 'value = 0'; echo 'tolerance = 1e-12'; echo 'source = "a load"'
  echo '[optimiser]'; echo 'max_evaluations = 3'
} > "$work/c.toml"
"$exe" calibrate "$work/c.toml" -o "$work/ref" -q || fail "the uninterrupted calibration"
n=$(ls "$work/ref/evaluations" | wc -l)
[[ $n -ge 8 ]] || fail "the reference made only $n runs"
count() { ls "$1/evaluations" 2>/dev/null | grep -c '^eval-.*\.json$'; }
executed() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['runs_executed'])" "$1/calibration.json"; }

kill_at_3_and_resume() {  # $1: directory, $2: the process to kill (a pid file), then the command
  local dir=$1 victim=$2; shift 2
  "$@" calibrate "$work/c.toml" -o "$dir" -q > "$dir.log" 2>&1 & local launcher=$!
  for _ in $(seq 1 600); do [[ $(count "$dir") -ge 3 ]] && break; sleep 0.05; done
  local pid
  pid=$(eval "$victim")
  [[ -n "$pid" ]] || fail "no process to kill"
  kill -9 $pid; { wait $launcher; } 2>/dev/null
  local f; f=$(count "$dir")
  [[ $f -lt $n ]] || fail "$dir: the calibration finished before it was killed ($f of $n runs)"
  [[ ! -e "$dir/calibrated.toml" ]] || fail "$dir: a killed calibration wrote calibrated.toml"
  "$@" calibrate "$work/c.toml" -o "$dir" -q || fail "$dir: the rerun"
  local e; e=$(executed "$dir")
  [[ $e -eq $((n - f)) ]] || fail "$dir: killed with $f of $n runs finished, the rerun ran $e (expected $((n - f)))"
  cmp "$work/ref/evaluations.csv" "$dir/evaluations.csv" || fail "$dir: other numbers than the uninterrupted run"
  echo "$dir: killed with $f of $n runs finished; the rerun ran $e"
}
kill_at_3_and_resume "$work/one" 'echo $launcher' "$exe"
if [[ "$with_mpi" == 1 && -x "$mpirun" ]]; then
  # rank 1: the thixodem process whose environment says OMPI_COMM_WORLD_RANK=1
  kill_at_3_and_resume "$work/two" \
    'for p in $(pgrep -f "thixodem calibrate $work/c.toml -o $work/two"); do tr "\0" "\n" < /proc/$p/environ 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1 && echo $p; done' \
    "$mpirun" --allow-run-as-root --oversubscribe -n 2 "$exe"
else
  echo "the mpirun case skipped (no MPI build or no mpirun)"
fi
