#!/usr/bin/env bash
# The same calibration run by one process and by `mpirun -n 2`, each in a fresh output
# directory (no shared cache): the points, observables and residuals (evaluations.csv) and the
# calibrated scene must be the same bit for bit, and the MPI run must really have used rank 1.
# Usage: same_results_1_and_2_ranks.sh THIXODEM CALIBRATION.toml MPIRUN WORKDIR WITH_MPI(0|1)
# Exit 77 (ctest: skipped) when thixodem was built without MPI or no mpirun is found.
set -u
exe=$1 cal=$2 mpirun=$3 work=$4 with_mpi=$5
if [[ "$with_mpi" != 1 ]]; then echo "skipped: thixodem was built without MPI (THIXODEM_WITH_MPI=OFF)"; exit 77; fi
if [[ -z "$mpirun" || ! -x "$mpirun" ]]; then echo "skipped: no mpirun found"; exit 77; fi
rm -rf "$work" && mkdir -p "$work" || exit 1
"$exe" calibrate "$cal" -o "$work/one" -q || { echo "the 1-rank run failed"; exit 1; }
# --oversubscribe: 2 ranks on a machine that may have fewer free slots; root: containers
"$mpirun" --allow-run-as-root --oversubscribe -n 2 "$exe" calibrate "$cal" -o "$work/two" -q ||
  { echo "the 2-rank run failed"; exit 1; }
cmp "$work/one/evaluations.csv" "$work/two/evaluations.csv" || { echo "evaluations.csv differs"; exit 1; }
# the marks carry the date: compare with it blanked (the two runs may straddle midnight)
diff <(sed -E 's/thixodem calibrate [0-9]{4}-[0-9]{2}-[0-9]{2}/thixodem calibrate DATE/' "$work/one/calibrated.toml") \
     <(sed -E 's/thixodem calibrate [0-9]{4}-[0-9]{2}-[0-9]{2}/thixodem calibrate DATE/' "$work/two/calibrated.toml") ||
  { echo "calibrated.toml differs"; exit 1; }
grep -q '"ranks": 1' "$work/one/calibration.json" || { echo "the 1-rank run did not report 1 rank"; exit 1; }
grep -q '"ranks": 2' "$work/two/calibration.json" || { echo "the mpirun run did not report 2 ranks"; exit 1; }
grep -q '"rank": 1' "$work/two/calibration.json" || { echo "no run of the mpirun calibration ran on rank 1"; exit 1; }
n=$(($(wc -l < "$work/one/evaluations.csv") - 1))
echo "same $n evaluations with 1 rank and with 2 ranks"
