#!/usr/bin/env bash
# Wall time of one batch of evaluations against the number of MPI ranks (bench/RESULTS.md,
# "Ensembles over MPI ranks"). The load: `thixodem calibrate` with the dem evaluator on the
# standard settling scene (scenes/dem/settle.toml: 5903 spheres poured into a beaker) cut to
# DURATION_S of simulated time, 4 conditions (particle friction 0.2, 0.3, 0.4, 0.5), so one
# point is a batch of 4 independent DEM runs; 1 point; every run on 1 OpenMP thread
# (--threads 1), so K ranks use K cores. Each rank count runs in a fresh output directory (no
# cache), and the evaluations must come out the same bit for bit.
# Usage: bench/ensemble/bench_ensemble.sh build/app/thixodem [WORKDIR] [DURATION_S] [RANKS...]
# SESSION_PER_RANK=1: each rank (and the 1-rank process) runs in a session of its own (setsid),
# so that Linux's autogroup scheduling (/proc/sys/kernel/sched_autogroup_enabled) gives each
# the CPU share of a session: with autogroup on, all the ranks of one terminal session share
# ONE session's share against the machine's other sessions, so on a busy shared machine K
# ranks get no more CPU than one process (on a cluster node, each rank has its own core).
set -eu
exe=$(realpath "$1"); work=${2:-out/bench-ensemble}; duration=${3:-0.1}; shift $(( $# < 3 ? $# : 3 ))
ranks=("$@"); [[ ${#ranks[@]} -gt 0 ]] || ranks=(1 2)
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$work" && mkdir -p "$work"
sed -E "s/^duration_s = [0-9.]+/duration_s = $duration/" "$src/scenes/dem/settle.toml" > "$work/settle.toml"
{
  echo 'base_scene = "settle.toml"'; echo 'evaluator = "dem"'
  echo '[[free]]'; echo 'key = "contact.wall.friction"'; echo 'mode = "absolute"'; echo 'lower = 0.1'; echo 'upper = 0.6'; echo 'start = 0.3'
  for f in 0.2 0.3 0.4 0.5; do
    echo '[[condition]]'; echo "name = \"friction $f\""; echo "set = { \"contact.particle.friction\" = $f }"
  done
  echo '[[target]]'; echo 'condition = "friction 0.2"'; echo 'observable = "gravitational_J"'; echo 'value = 0'
  echo 'tolerance = 1e-9'; echo 'source = "a load, not a fit"'
  echo '[optimiser]'; echo 'max_evaluations = 1'
} > "$work/calibrate-settle.toml"
echo "$(date -u '+%F %T') UTC, git $(git -C "$src" rev-parse --short HEAD), $(nproc) CPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg); autogroup $(cat /proc/sys/kernel/sched_autogroup_enabled 2>/dev/null || echo '?'), a session per rank: ${SESSION_PER_RANK:-0}"
printf "%6s %16s %18s  %s\n" ranks "command wall [s]" "batch of 4 [s]" "each run: rank, wall [s]"
for k in "${ranks[@]}"; do
  wrap=(); [[ "${SESSION_PER_RANK:-0}" == 1 ]] && wrap=(setsid -w)
  if [[ $k -eq 1 ]]; then cmd=("${wrap[@]}" "$exe"); else cmd=(mpirun --allow-run-as-root --oversubscribe -n "$k" "${wrap[@]}" "$exe"); fi
  t0=$(date +%s.%N)
  "${cmd[@]}" calibrate "$work/calibrate-settle.toml" -o "$work/k$k" --threads 1 -q
  t1=$(date +%s.%N)
  /usr/bin/python3 -c "
import json
j = json.load(open('$work/k$k/calibration.json'))
e = j['evaluations'][0]
print('%6d %16.2f %18.2f  %s' % ($k, $t1 - $t0, e['wall_s'], ', '.join('%d: %.2f' % (r['rank'], r['wall_s']) for r in e['runs'])))"
  cmp "$work/k1/evaluations.csv" "$work/k$k/evaluations.csv"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg); evaluations.csv identical for every rank count"
