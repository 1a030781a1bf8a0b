#!/usr/bin/python3
"""Top view of a flow-table run's final deposits, like the paper's Figs 2-3 (b).

    /usr/bin/python3 validation/plot_flowtable.py DIR/summary.json [-o DIR/topview.png]

Reads the run's summary.json (`thixodem run` of a flow-table scene, docs/COUPLING.md §8) and,
for every test time, the last snapshot of DIR/rest-<t>min/dem.h5 (positions, radii, classes):
one panel per test time, the particles seen from above as discs coloured by class (dispersed,
flocculated, clumped), the measured extents along x and y as a dashed box, the measured spread
as a solid circle centred on the deposit, and the experiment's Table 1 diameter as a dotted
circle about the cone's axis. Debian's matplotlib and h5py (python3-matplotlib, python3-h5py) are needed: they are not
the `python3` on PATH here.
"""
import argparse
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

CLASS_COLOURS = {0: "#f2c12e", 1: "#3b7dd8", 2: "#c23b22"}  # dispersed, flocculated, clumped
CLASS_NAMES = {0: "dispersed", 1: "flocculated", 2: "clumped"}


def last_snapshot(h5_file):
    with h5py.File(h5_file, "r") as f:
        snaps = sorted(f["snapshots"].keys())
        g = f["snapshots"][snaps[-1]]
        return g["position_m"][()], g["radius_m"][()], g["class_id"][()], float(g.attrs["time_s"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary", help="summary.json of a flow-table run")
    ap.add_argument("-o", "--output", help="PNG to write (default: topview.png beside the summary)")
    a = ap.parse_args()
    with open(a.summary, encoding="utf-8") as f:
        s = json.load(f)
    if s.get("test") != "flow-table":
        print(f"{a.summary}: not a flow-table summary (test = {s.get('test')!r})", file=sys.stderr)
        return 2
    run_dir = os.path.dirname(os.path.abspath(a.summary))
    out = a.output or os.path.join(run_dir, "topview.png")
    tests = s["tests"]
    fig, axes = plt.subplots(1, len(tests), figsize=(5.2 * len(tests), 5.4), squeeze=False)
    half = 0.5 * s["geometry"]["table_diameter_mm"]
    for ax, t in zip(axes[0], tests):
        x, r, cls, time_s = last_snapshot(os.path.join(run_dir, t["dir"], "dem.h5"))
        order = x[:, 2].argsort()  # the highest drawn last, as seen from above
        discs = [Circle((1e3 * x[i, 0], 1e3 * x[i, 1]), 1e3 * r[i]) for i in order]
        pc = PatchCollection(discs, facecolors=[CLASS_COLOURS.get(int(cls[i]), "grey") for i in order],
                             edgecolors="black", linewidths=0.2)
        ax.add_collection(pc)
        dx, dy = t["diameters_mm"]
        cx, cy = t["centre_mm"]  # the middle of the deposit's two extents
        ax.add_patch(Circle((cx, cy), 0.5 * t["spread_diameter_mm"], fill=False, color="black", lw=1.2,
                            label=f"simulated {t['spread_diameter_mm']:.0f} mm"))
        ax.add_patch(Rectangle((cx - 0.5 * dx, cy - 0.5 * dy), dx, dy, fill=False, ls="--", lw=0.8,
                               color="grey", label=f"extents {dx:.0f} x {dy:.0f} mm"))
        if t.get("table1_diameter_mm"):
            ax.add_patch(Circle((0.0, 0.0), 0.5 * t["table1_diameter_mm"], fill=False, ls=":", lw=1.5,
                                color="green", label=f"Table 1 {t['table1_diameter_mm']:.0f} mm"))
        for k, name in CLASS_NAMES.items():
            ax.plot([], [], "o", color=CLASS_COLOURS[k], label=f"{name} ({int((cls == k).sum())})")
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        rest = "" if t.get("came_to_rest") else ", NOT at rest"
        ax.set_title(f"rest {t['rest_min']:g} min (t = {time_s:.2f} s{rest})")
        ax.legend(loc="upper right", fontsize=7)
    series = s.get("series")
    fig.suptitle(f"{s.get('name', '')}: flow table, series {series if series else 'custom'}")
    fig.tight_layout()
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out)  # atomically: a reader never sees half a PNG
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
