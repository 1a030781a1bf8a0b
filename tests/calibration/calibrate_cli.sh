#!/usr/bin/env bash
# `thixodem calibrate` end to end: the outputs, a rerun in the same directory that reads every
# run from the evaluation cache and gives the same numbers, and bad input refused with exit
# status 2, the file, line and key, before any output is written.
# Usage: calibrate_cli.sh THIXODEM CALIBRATION.toml WORKDIR
set -u
exe=$1 cal=$2 work=$3
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work" || exit 1
out=$("$exe" calibrate "$cal" -o "$work/a" 2>&1) || fail "first run: $out"
for f in calibrated.toml calibration.json evaluations.csv; do [[ -s "$work/a/$f" ]] || fail "no $f"; done
[[ "$out" == *"eval 1/"* && "$out" == *"objective"* && "$out" == *"best: evaluation"* ]] || fail "progress lines: $out"
grep -q '"runs_from_cache": 0,' "$work/a/calibration.json" || fail "a fresh run read from the cache"
cp "$work/a/evaluations.csv" "$work/first.csv"
out=$("$exe" calibrate "$cal" -o "$work/a" -q 2>&1) || fail "rerun: $out"
grep -q '"runs_executed": 0,' "$work/a/calibration.json" || fail "the rerun ran evaluations again"
cmp "$work/first.csv" "$work/a/evaluations.csv" || fail "the rerun gave other numbers"
# the calibrated scene is a scene: it reads, and the kinetics command runs it
"$exe" kinetics "$work/a/calibrated.toml" -o "$work/k" -q || fail "calibrated.toml does not run"
grep -q "# calibrated by thixodem calibrate" "$work/a/calibrated.toml" || fail "no marked line"
# bad input: a typo in a key
sed 's/^upper = /uper = /' "$cal" > "$work/typo.toml"
sed -i "s#^base_scene = \"#base_scene = \"$(dirname "$cal")/#" "$work/typo.toml"
out=$("$exe" calibrate "$work/typo.toml" -o "$work/b" 2>&1); rc=$?
[[ $rc -eq 2 ]] || fail "a typo: exit status $rc: $out"
[[ "$out" == *"typo.toml:"*"upper"* ]] || fail "a typo: message $out"
[[ ! -e "$work/b/calibrated.toml" ]] || fail "bad input wrote calibrated.toml"
echo "ok"
