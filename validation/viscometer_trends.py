#!/usr/bin/python3
"""The paper's qualitative findings (§3.3, Figs 7-10) checked on viscometer runs.

    /usr/bin/python3 validation/viscometer_trends.py DIR/summary.json [DIR2/summary.json ...]

Each summary.json is one `thixodem run` of a viscometer scene (one series, one unit reading,
one shear reading, several rest times). Prints, per run, the loop areas and torques per rest time
and whether each of the paper's trends holds:
  1. the loop area grows with rest time (for each series);
  2. the torque at a given speed rises with rest time (every speed of the up curve);
  3. the up curve lies above the down curve (counted over the speeds of every test);
and, over the runs given, for each (unit reading, shear reading):
  4. at 10 min of rest the loop area orders series 1 > 2 > 3.
Exit status 0 always (a report, not a test); the table is Markdown.
"""
import json
import sys
from collections import defaultdict


def trends(s):
    loops = sorted(s["loops"], key=lambda l: l["rest_min"])
    areas = [l["loop_area_Nm_rpm"] for l in loops]
    grows = all(b > a for a, b in zip(areas, areas[1:])) if len(areas) > 1 else None
    up = [{lv["rpm"]: lv["torque_Nm"] for lv in l["levels"] if lv["direction"] == "up"} for l in loops]
    down = [{lv["rpm"]: lv["torque_Nm"] for lv in l["levels"] if lv["direction"] == "down"} for l in loops]
    rises = None
    if len(up) > 1:
        rises = all(all(b[r] > a[r] for r in a if r in b) for a, b in zip(up, up[1:]))
    pairs = [(u[r], d[r]) for u, d in zip(up, down) for r in d if r in u]
    above = (sum(1 for a, b in pairs if a > b), len(pairs))
    return loops, grows, rises, above


def mark(x):
    return "n/a" if x is None else ("yes" if x else "no")


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__)
        return 0
    at10 = defaultdict(dict)
    print("| run | series | units | shear | rest (min): loop area (grids) | area grows | torque rises | up above down |")
    print("|---|---|---|---|---|---|---|---|")
    for path in sys.argv[1:]:
        with open(path, encoding="utf-8") as f:
            s = json.load(f)
        loops, grows, rises, above = trends(s)
        u = s["units"]
        key = (u["kinetics"], u["shear_model"])
        for l in loops:
            if abs(l["rest_min"] - 10) < 1e-9:
                at10[key][s["series"]] = l["loop_area_Nm_rpm"]
        areas = ", ".join(f"{l['rest_min']:g}: {l['loop_area_grids']:.1f}" for l in loops)
        print(f"| {s['name']} | {s['series']} | {u['kinetics']} | {u['shear_model']} | {areas} | "
              f"{mark(grows)} | {mark(rises)} | {above[0]} of {above[1]} speeds |")
    for (units, shear), by_series in sorted(at10.items()):
        if len(by_series) == 3:
            ordered = by_series[1] > by_series[2] > by_series[3]
            print(f"\nat 10 min, {units} / {shear}: series 1 > 2 > 3: {mark(ordered)} "
                  f"({', '.join(f'{k}: {v * 1e6:.0f} uN m rpm' for k, v in sorted(by_series.items()))})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
