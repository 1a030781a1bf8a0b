#!/usr/bin/python3
"""Torque-speed hysteresis loops of a viscometer run, like the paper's Figs 7-9.

    /usr/bin/python3 validation/plot_loops.py DIR/summary.json [-o DIR/loops.png]

Reads the run's summary.json (`thixodem run`, docs/CLI.md) and draws, for every test time, the
up curve (filled markers) and the down curve (open markers) of the steady torque against the
rotor speed, with the torque's standard deviation as error bars, on the paper's grid
(50 uN m x 0.5 rpm per grid cell when the torques are in its range). Debian's matplotlib
(python3-matplotlib) is needed: it is not the `python3` on PATH here.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary", help="summary.json of a viscometer run")
    ap.add_argument("-o", "--output", help="PNG to write (default: loops.png beside the summary)")
    a = ap.parse_args()
    with open(a.summary, encoding="utf-8") as f:
        s = json.load(f)
    out = a.output or os.path.join(os.path.dirname(os.path.abspath(a.summary)), "loops.png")
    loops = s.get("loops", [])
    if not loops:
        print(f"{a.summary}: no loops to plot", file=sys.stderr)
        return 1
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=120)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    top = 0.0
    for k, loop in enumerate(loops):
        c = colours[k % len(colours)]
        label = f"{loop['rest_min']:g} min rest"
        for direction, marker, fill in (("up", "o", c), ("down", "s", "none")):
            lv = [l for l in loop["levels"] if l["direction"] == direction]
            if direction == "down":  # the down curve starts at the top level
                ups = [l for l in loop["levels"] if l["direction"] == "up"]
                lv = ups[-1:] + lv
            rpm = [l["rpm"] for l in lv]
            t = [l["torque_Nm"] * 1e6 for l in lv]
            # the error bar: the torque's standard error where the run gives one, else the
            # spread of its samples (older summaries, windows shorter than two batches)
            err = [(l.get("torque_sem_Nm") if l.get("torque_sem_Nm") is not None else l["torque_std_Nm"]) * 1e6
                   for l in lv]
            top = max(top, max(t) if t else 0.0)
            ax.errorbar(rpm, t, yerr=err, color=c, marker=marker, mfc=fill, capsize=2,
                        linestyle="-" if direction == "up" else "--",
                        label=f"{label}, {direction}")
        ax.annotate(f"{loop['loop_area_grids']:.1f} grids", xy=(loop["levels"][0]["rpm"], 0),
                    xytext=(0.02, 0.95 - 0.05 * k), textcoords="axes fraction", color=c, fontsize=8)
    ax.set_xlabel("rotor speed (rpm)")
    ax.set_ylabel("torque (µN·m)")
    units = s.get("units", {})
    ax.set_title(f"{s.get('test', 'viscometer')} series {s.get('series', '?')}, "
                 f"{units.get('kinetics', '')} reading, {units.get('shear_model', '')}", fontsize=9)
    ax.set_xlim(0, 10.5)
    ax.set_ylim(0, top * 1.1 if top > 0 else 1)
    if top < 2000:  # the paper's grid: 50 µN·m × 0.5 rpm
        ax.set_xticks([x * 0.5 for x in range(22)], minor=True)
        ax.set_yticks([y * 50 for y in range(int(top * 1.1 / 50) + 2)], minor=True)
        ax.grid(which="minor", linewidth=0.3)
    ax.grid(which="major", linewidth=0.6)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    tmp = out + ".tmp"
    fig.savefig(tmp, format="png")
    os.replace(tmp, out)  # atomic: a complete PNG or none
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
