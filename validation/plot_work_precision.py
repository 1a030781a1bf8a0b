#!/usr/bin/python3
"""Work-precision plot of `thixodem bench kinetics`.

Usage (Debian's python3, which has matplotlib; the python3 on PATH may not):
    /usr/bin/python3 validation/plot_work_precision.py out/bench-kinetics/work_precision.csv [-o PNG]

Left: error against the reference versus wall time per 10-segment prediction, one line per
integrator (points labelled with their rtol), the speed target box (< 100 us, < 1e-7) and the
closed forms' cost as vertical lines. Right: error versus the requested rtol.
The PNG is written next to the CSV (work_precision.png) unless -o is given.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    for r in rows:
        for k in ("rtol", "atol", "max_error", "error_vs_exact_rest", "us_per_prediction"):
            r[k] = float(r[k])
    return rows


def print_markdown(rows):
    def e(x):
        return "–" if math.isnan(x) else f"{x:.2e}"

    print("| method | rtol | atol | max error | error vs exact rest | µs / prediction | steps | RHS | Jac | failed steps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        tol = f"{r['rtol']:.0e}" if r["rtol"] > 0 else "–"
        atol = f"{r['atol']:.0e}" if r["atol"] > 0 else "–"
        print(f"| {r['method']} | {tol} | {atol} | {e(r['max_error'])} | {e(r['error_vs_exact_rest'])} | "
              f"{r['us_per_prediction']:.2f} | {r['steps']} | {r['rhs_evals']} | {r['jac_evals']} | {r['err_test_fails']} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="work_precision.csv written by `thixodem bench kinetics`")
    ap.add_argument("-o", "--output", help="PNG path (default: work_precision.png next to the CSV)")
    ap.add_argument("--title", default="", help="extra title text, e.g. the machine")
    ap.add_argument("--markdown", action="store_true",
                    help="also print the table as Markdown (for bench/RESULTS.md)")
    a = ap.parse_args()
    rows = read_rows(a.csv)
    if a.markdown:
        print_markdown(rows)
    out = a.output or os.path.join(os.path.dirname(os.path.abspath(a.csv)), "work_precision.png")

    integrators = {}
    closed = []
    for r in rows:
        if r["rtol"] > 0:
            integrators.setdefault(r["method"], []).append(r)
        else:
            closed.append(r)

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    floor = 1e-17  # errors of exactly 0 are drawn on the floor of the log axis
    for name, rs in integrators.items():
        rs.sort(key=lambda r: -r["rtol"])
        x = [r["us_per_prediction"] for r in rs]
        y = [max(r["max_error"], floor) for r in rs]
        (line,) = ax.loglog(x, y, "o-", label=name)
        for r, xi, yi in zip(rs, x, y):
            ax.annotate(f"{r['rtol']:.0e}", (xi, yi), textcoords="offset points", xytext=(4, 3),
                        fontsize=6, color=line.get_color())
        ax2.loglog([r["rtol"] for r in rs], y, "o-", color=line.get_color(), label=name)
    costs = [r["us_per_prediction"] for r in closed if r["us_per_prediction"] > 0]
    for c in costs:
        ax.axvline(c, color="grey", lw=0.8, ls=":")
    if costs:  # one label for the group: the closed forms cost about the same
        ax.text(max(costs), 0.98, f" closed forms ({min(costs):.2g}-{max(costs):.2g} us)", rotation=90,
                fontsize=7, color="grey", va="top", transform=ax.get_xaxis_transform())
    # the speed target: < 100 us per prediction with error < 1e-7 (at rtol 1e-8)
    ax.fill_between([1e-3, 100.0], floor, 1e-7, color="green", alpha=0.08, label="target (< 100 us, < 1e-7)")
    ax.set_xlabel("wall time per 10-segment prediction [us]")
    ax.set_ylabel("max error of x_h, x_d, x_f at segment ends")
    ax.set_title("work-precision " + a.title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    xs = [r["us_per_prediction"] for r in rows if r["us_per_prediction"] > 0]
    if xs:
        ax.set_xlim(min(xs) / 2, max(xs) * 3)
    lo = [r["rtol"] for r in rows if r["rtol"] > 0]
    if lo:
        ax2.loglog([min(lo), max(lo)], [min(lo), max(lo)], "k--", lw=0.8, label="error = rtol")
    ax2.set_xlabel("requested rtol")
    ax2.set_ylabel("max error")
    ax2.set_title("error against tolerance")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=7)
    ax2.invert_xaxis()
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
