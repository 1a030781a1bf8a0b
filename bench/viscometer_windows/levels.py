"""Each level's torque re-read from a run's macro-step series (coupled.csv): the mean of every
macro step after a warm-up, with its standard error by batch means, and the same against a
reference run (the difference in units of the two standard errors combined). Optionally the
standard-error test of driver/viscometer_analysis.hpp replayed on the series (where it would have
stopped and what it would have read), for a work-precision table of the test's tolerance.

    /usr/bin/python3 bench/viscometer_windows/levels.py [--warmup DEG] [--batch DEG]
        [--replay TOL[,TOL...]] [--min-batches N] REF_RUN [RUN...]

Angles are the DEM's rotor angles (the `dem_rpm` column; `rpm` in runs without it). Prints
Markdown. Not a test: a reading aid for bench/RESULTS.md.
"""
import argparse
import collections
import csv
import math
import os
import statistics


def levels(run_dir):
    """{level: (rpm, direction, [(angle_deg_at_end_of_macro_step, torque_Nm_magnitude)])}"""
    out = collections.OrderedDict()
    with open(os.path.join(run_dir, "coupled.csv")) as f:
        for r in csv.DictReader(f):
            if r["kind"] != "1":  # macro steps only
                continue
            lv = int(r["level"])
            rpm = float(r["rpm"])
            dem_rpm = float(r.get("dem_rpm") or rpm)
            _, _, series = out.setdefault(lv, (rpm, "up" if r["direction_up"] == "1" else "down", []))
            angle = (series[-1][0] if series else 0.0) + float(r["dem_window_s"]) * dem_rpm * 6.0
            series.append((angle, abs(float(r["torque_Nm"]))))
    return out


def batch_means(series, start_deg, batch_deg, end_deg=None):
    batches = collections.defaultdict(list)
    for a, t in series:
        if a <= start_deg or (end_deg is not None and a > end_deg + 1e-9):
            continue
        batches[math.ceil((a - start_deg) / batch_deg - 1e-9) - 1].append(t)
    full = int(((end_deg if end_deg is not None else series[-1][0]) - start_deg) / batch_deg + 1e-9)
    return [statistics.fmean(batches[k]) for k in range(full) if batches.get(k)]


def mean_and_sem(series, start_deg, batch_deg, end_deg=None):
    b = batch_means(series, start_deg, batch_deg, end_deg)
    if not b:
        return float("nan"), float("nan"), 0
    sem = statistics.stdev(b) / math.sqrt(len(b)) if len(b) > 1 else float("nan")
    return statistics.fmean(b), sem, len(b)


def replay(series, warmup, batch, min_batches, tol):
    """Where the standard-error test would stop on this series, and its reading then."""
    for a, _ in series:
        n = int((a - warmup) / batch + 1e-9)
        if n < min_batches:
            continue
        m, sem, _ = mean_and_sem(series, warmup, batch, warmup + n * batch)
        if sem <= tol * m:
            return a, m, sem
    m, sem, _ = mean_and_sem(series, warmup, batch)
    return series[-1][0], m, sem


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--warmup", type=float, default=30.0)
    p.add_argument("--batch", type=float, default=10.0)
    p.add_argument("--min-batches", type=int, default=10)
    p.add_argument("--replay", default="")
    p.add_argument("runs", nargs="+")
    a = p.parse_args()
    ref = levels(a.runs[0])
    print(f"Level torques, mean after {a.warmup:g}° ± standard error (batches of {a.batch:g}°), µN·m; "
          f"against {os.path.basename(a.runs[0])}: difference % (z = difference / combined standard error)\n")
    print("| level | " + " | ".join(os.path.basename(r) for r in a.runs) + " |")
    print("|---|" + "---|" * len(a.runs))
    runs = [levels(r) for r in a.runs]
    for k, (rpm, dirn, s_ref) in ref.items():
        m0, e0, _ = mean_and_sem(s_ref, a.warmup, a.batch)
        cells = []
        for run in runs:
            if k not in run:
                cells.append("–")
                continue
            m, e, n = mean_and_sem(run[k][2], a.warmup, a.batch)
            cell = f"{m * 1e6:.0f} ± {e * 1e6:.0f} ({run[k][2][-1][0]:.0f}°)"
            if run is not runs[0]:
                z = (m - m0) / math.hypot(e, e0)
                cell += f" {100 * (m / m0 - 1):+.0f} % (z {z:+.1f})"
            cells.append(cell)
        print(f"| {rpm:g} {dirn} | " + " | ".join(cells) + " |")
    if a.replay:
        for run_dir, run in zip(a.runs, runs):
            print(f"\nThe standard-error test replayed on {os.path.basename(run_dir)} (warm-up {a.warmup:g}°, "
                  f"batches {a.batch:g}°, at least {a.min_batches}): stop angle, reading against the "
                  f"whole level's mean\n")
            print("| tolerance | " + " | ".join(f"{r:g} {d}" for r, d, _ in run.values())
                  + " | total angle (°) | mean abs error % | max abs error % |")
            print("|---|" + "---|" * (len(run) + 3))
            for tol in (float(x) for x in a.replay.split(",")):
                cells, total, errs = [], 0.0, []
                for rpm, dirn, s in run.values():
                    stop, m, _ = replay(s, a.warmup, a.batch, a.min_batches, tol)
                    whole, _, _ = mean_and_sem(s, a.warmup, a.batch)
                    errs.append(100 * (m / whole - 1))
                    total += stop
                    cells.append(f"{stop:.0f}° {errs[-1]:+.1f}")
                print(f"| {tol:g} | " + " | ".join(cells) + f" | {total:.0f} | "
                      f"{statistics.fmean(abs(e) for e in errs):.1f} | {max(abs(e) for e in errs):.1f} |")


if __name__ == "__main__":
    main()
