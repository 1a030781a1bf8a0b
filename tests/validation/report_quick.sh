#!/bin/sh
# validation/report.py --quick end to end: the runs of the small example scenes, REPORT.md with
# its sections and the figures; then --resume keeps the finished runs, continues an interrupted
# one with `thixodem run --restart` to the numbers it had, and reports a failing one (exit 1).
# Exit 77 (skipped) without Debian's python3 and its matplotlib/h5py.
# Usage: report_quick.sh SOURCE_DIR THIXODEM
set -eu
SRC=$1
EXE=$2
PY=/usr/bin/python3
if ! [ -x "$PY" ] || ! "$PY" -c "import matplotlib, numpy, h5py, tomllib" 2>/dev/null; then
  echo "skipped: $PY with matplotlib, numpy, h5py and tomllib (3.11+) is not available"
  exit 77
fi
T=$(mktemp -d /tmp/thixodem-report-test-XXXXXX)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; echo "--- stderr:"; cat "$T/err" || true; exit 1; }

# one reading in the DEM (the other through the kinetics alone) keeps the test near half a minute
"$PY" "$SRC/validation/report.py" --quick --readings si/refloc --thixodem "$EXE" --work "$T/work" \
  --report-dir "$T/out" --jobs 2 --threads 1 --progress-s 5 2> "$T/err" || fail "report.py exit $?"
R=$T/out/REPORT.md
[ -s "$R" ] || fail "no REPORT.md"
for s in "^\*\*Run time: " "^## Summary" "^## 1. Flow table against Table 1" "^### Parameters of the flow-table runs" \
         "^## 2. Viscometer loops" "^### Reading si/refloc" "^### Reading paper-table/refloc: the kinetics alone" \
         "^### The paper's trends, over the readings run" "^## 3. Eq 12 verification" \
         "^## 4. Kinetics work" "^## 5. Known deviations" "^### Modelling causes" \
         "^| 1 | 0 | 210 |" "^| 3 | 10 | 205 |" "loop area at 10 min: series 1 > 2 > 3" "Result: \*\*pass\*\*"; do
  grep -q -- "$s" "$R" || fail "REPORT.md lacks '$s'"
done
for f in flowtable-table1 loop-areas-si-refloc loops-series1-si-refloc loops-series2-si-refloc \
         loops-series3-si-refloc work_precision; do
  [ -s "$T/out/figures/$f.png" ] || fail "no figures/$f.png"
done
grep -q "ETA" "$T/err" || fail "no progress line with an ETA on stderr"
ls "$T"/out/.REPORT.md.tmp.* >/dev/null 2>&1 && fail "a temporary REPORT.md was left"

# --resume, through a wrapper that makes one run fail: 7 finished runs kept; an interrupted one
# (its summary.json gone, run.json marked interrupted) continued with `thixodem run --restart`
# to the numbers it had; the failing one named in the report, which is still written, exit 1
D=$T/work/flowtable-s2-seed3
cp "$D/summary.json" "$T/summary.before.json"
rm "$D/summary.json" "$T/work/flowtable-s3-seed5/summary.json"
"$PY" -c "import json,sys; p=sys.argv[1]; r=json.load(open(p)); r['status']='interrupted'; json.dump(r,open(p,'w'))" "$D/run.json"
cat > "$T/failing-thixodem" <<EOF2
#!/bin/sh
case "\$*" in *flowtable-s3-seed5*) echo "a failure made by the test" >&2; exit 1;; esac
exec "$EXE" "\$@"
EOF2
chmod +x "$T/failing-thixodem"
rc=0
"$PY" "$SRC/validation/report.py" --quick --readings si/refloc --thixodem "$T/failing-thixodem" --work "$T/work" \
  --report-dir "$T/out" --jobs 2 --threads 1 --resume 2> "$T/err" || rc=$?
[ "$rc" = 1 ] || fail "one run failing: exit status $rc, expected 1"
grep -q "7 kept from an earlier invocation, 2 to run" "$T/err" || fail "--resume did not keep 7 runs and run 2"
grep -q -- "--restart $D" "$D/log.txt" || fail "the interrupted run was not continued with --restart"
"$PY" - "$T/summary.before.json" "$D/summary.json" <<'PYEOF' || fail "the continued run's diameters differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
da = [t["spread_diameter_mm"] for t in a["tests"]]
db = [t["spread_diameter_mm"] for t in b["tests"]]
sys.exit(0 if da == db else f"{da} != {db}")
PYEOF
grep -q "7 of 9 runs kept from an earlier invocation" "$R" || fail "REPORT.md does not say which runs were kept"
grep -q "^- \*\*Runs failed: flowtable-s3-seed5\*\*" "$R" || fail "REPORT.md's summary does not name the failed run"
grep -q "^| 3 | 0 | 265 | [0-9.]* | " "$R" || fail "the failed run's series lost its other seed's row"
echo "ok: REPORT.md, $(ls "$T/out/figures" | wc -l) figures, resume, restart and a failed run"
