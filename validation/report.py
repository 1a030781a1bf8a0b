#!/usr/bin/python3
"""Regenerate validation/REPORT.md and validation/figures/ from fresh runs of thixodem.

    /usr/bin/python3 validation/report.py [--quick | --full] [--thixodem build/app/thixodem]
        [--work build/validation-runs] [--jobs K] [--threads T] [--seeds N]
        [--max-window-s S] [--readings si/refloc,paper-table/refloc] [--resume] [--plan]

Runs, each into its own folder under the work directory (DIR/<run id>/: scene.toml as run,
run.json, the command's log and outputs): the flow-table scenes of the three mortars with
several seeds (Table 1), the viscometer scenes at the paper's test times under the configured
readings (Figs 7-10), `thixodem verify eq12 --json`, `thixodem bench kinetics --json` and, for
readings not simulated in the DEM, the kinetics alone (`thixodem kinetics point`). Then writes
REPORT.md (temporary file, renamed) and the PNG figures. What each configuration runs and
costs: validation/README.md. Debian's python3 (matplotlib, numpy, h5py), not the PATH one.

K runs go at a time, each `thixodem run --threads T` (a process pool; default K = 2, T = 1 on
two cores). SIGINT/SIGTERM are passed on to the runs, which write their checkpoints; then
`--resume` keeps every finished run whose scene text, thread count and build are unchanged,
continues interrupted ones with `thixodem run --restart`, and runs the rest.
"""
import argparse
import datetime as dt
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import report_analysis as ra  # noqa: E402
from report_analysis import SERIES  # noqa: E402
from report_markdown import plot_flowtable_bars, plot_loop_areas, shown_path, write_report  # noqa: E402
from report_runs import (ROOT, Run, Runner, estimate_core_s, fmt_s, run_json, set_scene_value,  # noqa: E402
                         toml_list, toml_loads)

PY = "/usr/bin/python3"

# ---- configurations ------------------------------------------------------------------------------
# Each: the flow-table and viscometer scenes (per series), the seeds of the flow table, the
# readings simulated in the DEM, the cap on each viscometer level's DEM window (None = the
# scene's), and the bench options. The estimates are in validation/README.md.
ALL_READINGS = ["si/refloc", "paper-table/refloc", "si/eq12", "paper-table/eq12"]
# The bundled paper scenes at the paper's test times (default and full differ only in what they run).
PAPER_SCENES = {
    "flow_scene": {s: f"scenes/paper/flowtable-series{s}.toml" for s in SERIES},
    "visc_scene": {s: f"scenes/paper/viscometer-series{s}.toml" for s in SERIES},
    "set_series": False,
    "visc_rest": None,  # the scenes' (the paper's test times)
}
CONFIGS = {
    "quick": {
        "what": "the small example scenes (300 particles) standing in for each series: a test of the "
                "report's machinery, not a measurement",
        "flow_scene": {s: "scenes/examples/small-flowtable.toml" for s in SERIES},
        "visc_scene": {s: "scenes/examples/small-viscometer.toml" for s in SERIES},
        "set_series": True,  # the example scenes are series 1: set `series` per mortar
        "visc_rest": {1: [0, 10], 2: [0, 10], 3: [0, 10]},
        "seeds": 2,
        "seed_step": 2,  # the small cone's fill jams at seeds 2 and 4 (exit 2): 3, 5, 7, ...
        "readings": ["si/refloc", "paper-table/refloc"],
        "max_window_s": 0.08,  # the scene's 0.15 s halved: the machinery, in half the time
        "flow_overrides": [("spread", "max_s", "0.3", "quick: half the scene's spread time")],
        "bench": ["--rtols", "1e-6,1e-8", "--min-seconds", "0.002", "--no-gsl"],
    },
    "default": {
        "what": "the paper's scenes; the viscometer in the scenes' paper-table reading (the flow table's "
                "calibration) only, each level's DEM window capped; the si reading through the kinetics alone",
        **PAPER_SCENES,
        "seeds": 2,
        "readings": ["paper-table/refloc"],
        "max_window_s": 0.3,
        "bench": ["--min-seconds", "0.005"],
    },
    "full": {
        "what": "the paper's scenes as they are: every reading (units and shear model) in the DEM at "
                "every test time, three seeds of every flow table",
        **PAPER_SCENES,
        "seeds": 3,
        "readings": ALL_READINGS,
        "max_window_s": None,
        "bench": [],
    },
}


def build_plan(cfg, a):
    runs = []
    for series in SERIES:
        src = cfg["flow_scene"][series]
        base = open(os.path.join(ROOT, src), encoding="utf-8").read()
        if cfg["set_series"]:
            base = set_scene_value(base, "", "series", str(series), "this mortar")
        for table, key, value, note in cfg.get("flow_overrides", []):
            base = set_scene_value(base, table, key, value, note)
        seed0 = int(toml_loads(base).get("seed", 1))
        for k in range(a.seeds):
            text, seed = base, seed0 + k * cfg.get("seed_step", 1)
            if k:
                text = set_scene_value(text, "", "seed", str(seed), f"repeat {k + 1} of {a.seeds}")
            text = set_scene_value(text, "", "threads", str(a.threads), "the report's thread count per run")
            text = set_scene_value(text, "", "name", f'"flowtable-s{series}-seed{seed}"', "run id")
            runs.append(Run(f"flowtable-s{series}-seed{seed}", "flow-table", src, text,
                            {"series": series, "seed": seed}, estimate_core_s(toml_loads(text))))
    for reading in a.readings:
        units, shear = reading.split("/")
        for series in SERIES:
            src = cfg["visc_scene"][series]
            text = open(os.path.join(ROOT, src), encoding="utf-8").read()
            if cfg["set_series"]:
                text = set_scene_value(text, "", "series", str(series), "this mortar")
            if cfg["visc_rest"]:
                text = set_scene_value(text, "", "rest_min", toml_list(cfg["visc_rest"][series]),
                                       "the configuration's test times")
            sc = toml_loads(text)
            if sc.get("units", "si") != units:
                text = set_scene_value(text, "", "units", f'"{units}"', "the reading")
            if sc.get("shear_model", "refloc") != shear:
                text = set_scene_value(text, "", "shear_model", f'"{shear}"', "the reading")
            if a.max_window_s:
                old = sc.get("protocol", {}).get("steady", {}).get("max_window_s", 4)
                if a.max_window_s < old:
                    text = set_scene_value(text, "protocol.steady", "max_window_s", f"{a.max_window_s:g}",
                                           "each level's DEM window capped to fit the time budget")
            text = set_scene_value(text, "", "threads", str(a.threads), "the report's thread count per run")
            rid = f"viscometer-s{series}-{units}-{shear}"
            text = set_scene_value(text, "", "name", f'"{rid}"', "run id")
            runs.append(Run(rid, "viscometer", src, text, {"series": series, "reading": reading},
                            estimate_core_s(toml_loads(text))))
    return runs



# ---- kinetics-only indicators --------------------------------------------------------------------
PROTOCOL_RPM = [0.5, 1, 2.5, 5, 10, 5, 2.5, 1, 0.5]  # §3.3


def kinetics_indicators(thixodem, reading, rests):
    """For a reading not run in the DEM: the kinetic state at each test time (rest, Eqs 1/3/4),
    after the loop's 9 levels of 30 s at their mean analytic shear rate 2w (the population ODE,
    or Eq 12 exact for shear_model eq12), and at rest at the loop's end (`thixodem kinetics
    point`). Structure indicators, not the torque trends."""
    units, shear = reading.split("/")
    gamma = sum(2 * 2 * 3.141592653589793 * r / 60 for r in PROTOCOL_RPM) / len(PROTOCOL_RPM)
    tstar = 30.0 * len(PROTOCOL_RPM)
    rows = []
    for series in SERIES:
        for t0 in rests[series]:
            base = [thixodem, "kinetics", "point", "--series", str(series), "--t0-min", f"{t0:g}",
                    "--units", units, "--json"]
            rest, _ = run_json(base + ["--tstar-s", "0", "--shear-rate", "0"])
            after, _ = run_json(base + ["--tstar-s", f"{tstar:g}", "--shear-rate", f"{gamma:.6g}"])
            # the same time at rest: the rest state (Eqs 1/3/4) at the loop's end, for both shear models
            still, _ = run_json([thixodem, "kinetics", "point", "--series", str(series), "--t0-min",
                                 f"{t0 + tstar / 60.0:.12g}", "--units", units, "--json", "--tstar-s", "0",
                                 "--shear-rate", "0"])
            xf_after = after["ode_refloc"] if shear == "refloc" else after["eq12_exact"]
            rows.append({"series": series, "t0_min": t0, "x_f": rest["x_f"], "x_h": rest["x_h"],
                         "k_nt": rest["k_nt"], "x_f_after": xf_after, "x_f_still": still["x_f"],
                         "clamped": rest["clamped"] or after["clamped"] or still["clamped"]})
    return {"reading": reading, "shear_rate_per_s": gamma, "tstar_s": tstar, "rows": rows}



# ---- main ----------------------------------------------------------------------------------------
def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--thixodem", default=os.path.join(ROOT, "build", "app", "thixodem"))
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "validation-runs"),
                    help="where each run gets its folder (default build/validation-runs)")
    ap.add_argument("--report-dir", default=HERE, help="where REPORT.md and figures/ go (default validation/)")
    grp = ap.add_mutually_exclusive_group()
    grp.add_argument("--quick", dest="config", action="store_const", const="quick",
                     help="the small example scenes: a minute, the machinery only")
    grp.add_argument("--full", dest="config", action="store_const", const="full",
                     help="everything at the paper's scale (hours: validation/README.md)")
    grp.add_argument("--config", choices=sorted(CONFIGS))
    ap.add_argument("--jobs", type=int, default=None, help="runs at a time (default: 2, or 1 on one core)")
    ap.add_argument("--threads", type=int, default=None,
                    help="DEM threads per run (default: cores / jobs, at least 1)")
    ap.add_argument("--seeds", type=int, default=None, help="flow-table runs per series (the configuration's)")
    ap.add_argument("--max-window-s", type=float, default=None,
                    help="cap on each viscometer level's DEM window, s (0: the scenes'; default: the configuration's)")
    ap.add_argument("--readings", default=None,
                    help=f"readings run in the DEM, comma-separated, of {', '.join(ALL_READINGS)}")
    ap.add_argument("--flow-scenes", metavar="S1,S2,S3", default=None,
                    help="the flow-table scenes of series 1, 2, 3 instead of the configuration's "
                         "(e.g. the calibrated.toml files of thixodem calibrate)")
    ap.add_argument("--visc-scenes", metavar="S1,S2,S3", default=None,
                    help="the viscometer scenes of series 1, 2, 3 instead of the configuration's")
    ap.add_argument("--resume", action="store_true",
                    help="keep finished runs whose scene, threads and build are unchanged; restart interrupted ones")
    ap.add_argument("--plan", action="store_true", help="print the runs and their estimates, run nothing")
    ap.add_argument("--progress-s", type=float, default=30.0, help="seconds between progress lines")
    a = ap.parse_args(argv)
    a.argv = argv
    a.config = a.config or "default"
    cfg = dict(CONFIGS[a.config])
    for opt, key in (("flow_scenes", "flow_scene"), ("visc_scenes", "visc_scene")):
        given = getattr(a, opt)
        if given is None:
            continue
        paths = [p for p in given.split(",") if p]
        if len(paths) != 3:
            ap.error(f"--{opt.replace('_', '-')}: three scenes (series 1, 2, 3), got {len(paths)}")
        for p in paths:
            if not os.path.isfile(p):
                ap.error(f"--{opt.replace('_', '-')}: {p}: no such file")
        cfg[key] = {s: shown_path(os.path.abspath(p)) for s, p in zip(SERIES, paths)}
    cores = os.cpu_count() or 1
    a.jobs = a.jobs or min(2, cores)
    a.threads = a.threads or max(1, cores // a.jobs)
    a.seeds = a.seeds if a.seeds is not None else cfg["seeds"]
    if a.seeds < 1:
        ap.error("--seeds: at least 1")
    mw = a.max_window_s if a.max_window_s is not None else cfg["max_window_s"]
    a.max_window_s = mw if mw else None
    a.readings = [r for r in (a.readings.split(",") if a.readings is not None else cfg["readings"]) if r]
    for r in a.readings:
        if r not in ALL_READINGS:
            ap.error(f"--readings: {r!r} is not one of {', '.join(ALL_READINGS)}")
    a.thixodem = os.path.abspath(a.thixodem)  # the runs start in the source tree
    a.work = os.path.abspath(a.work)
    a.report_dir = os.path.abspath(a.report_dir)
    return a, cfg


def main(argv):
    a, cfg = parse_args(argv)
    started = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M")
    t0 = time.monotonic()
    if not os.access(a.thixodem, os.X_OK):
        print(f"report.py: {a.thixodem}: no thixodem executable (build it, or give --thixodem)", file=sys.stderr)
        return 2
    a.version = subprocess.run([a.thixodem, "--version"], capture_output=True, text=True).stdout.strip()
    runs = build_plan(cfg, a)
    if a.plan:
        tot = sum(r.est_core_s for r in runs)
        for r in runs:
            print(f"{r.id:40s} {r.src:45s} ~{fmt_s(r.est_core_s)} core")
        print(f"{len(runs)} runs, ~{fmt_s(tot)} core time: ~{fmt_s(tot / (a.jobs * a.threads))} wall with "
              f"{a.jobs} job(s) x {a.threads} thread(s) (cost model: validation/README.md)")
        return 0
    os.makedirs(a.work, exist_ok=True)
    figdir = os.path.join(a.report_dir, "figures")
    os.makedirs(figdir, exist_ok=True)

    # the quick parts first: they time the kinetics on a machine the DEM runs do not load yet
    eq12, rc = run_json([a.thixodem, "verify", "eq12", "--json"], ok=(0, 1))
    bench_dir = os.path.join(a.work, "bench-kinetics")
    bench, _ = run_json([a.thixodem, "bench", "kinetics", "--json", "-o", bench_dir] + cfg["bench"])
    rests = {}
    for s in SERIES:
        sc = toml_loads(open(os.path.join(ROOT, cfg["visc_scene"][s]), encoding="utf-8").read())
        rests[s] = cfg["visc_rest"][s] if cfg["visc_rest"] else sc.get("rest_min", [0, 10])
    kin_only = [kinetics_indicators(a.thixodem, r, rests) for r in ["si/refloc", "paper-table/refloc"]
                if r not in a.readings]

    runner = Runner(a, runs)
    runner.run_all()
    if runner.stopping:
        print("report.py: stopped; REPORT.md not written; continue with the same options and --resume",
              file=sys.stderr)
        return 130
    failed = [r for r in runs if r.status not in ("done", "kept")]
    if failed:  # the report is still written, from the runs that finished, with these listed
        print(f"report.py: runs failed: {', '.join(r.id for r in failed)} (logs: {a.work}/<run>/log.txt)",
              file=sys.stderr)
    good = [r for r in runs if r.status in ("done", "kept")]

    def summary(r):
        return json.load(open(os.path.join(a.work, r.id, "summary.json"), encoding="utf-8"))

    flow = [(r.meta["seed"], summary(r)) for r in good if r.kind == "flow-table"]
    visc = {rd: [summary(r) for r in good if r.kind == "viscometer" and r.meta["reading"] == rd] for rd in a.readings}
    trends = {rd: ra.viscometer_trends(sums) for rd, sums in visc.items()}
    ft_rows = ra.flow_table_rows(flow)

    def params(kind):
        """The scenes as run, the first run of each series (its scene's own seed, the first
        reading): the report's own settings appear as marked lines."""
        first = {}
        for r in runs:
            if r.kind == kind:
                first.setdefault(r.meta["series"], r)
        return ra.merge_parameters({s: ra.scene_parameters(r.text) for s, r in first.items()})

    results = {"flow_rows": ft_rows, "flow_trends": ra.flow_table_trends(ft_rows), "visc": visc, "trends": trends,
               "combined": ra.combine_readings(trends), "eq12": eq12, "bench": bench, "kin_only": kin_only,
               "flow_params": params("flow-table"), "visc_params": params("viscometer")}

    # figures: written fresh; stale ones of another configuration removed
    made = set()

    def fig(name):
        made.add(name)
        return os.path.join(figdir, name)

    plot_flowtable_bars(ft_rows, fig("flowtable-table1.png"))
    for rd, sums in visc.items():
        tag = rd.replace("/", "-")
        plot_loop_areas({rd: sums}, fig(f"loop-areas-{tag}.png"))
        for r in good:
            if r.kind == "viscometer" and r.meta["reading"] == rd:
                subprocess.run([PY, os.path.join(HERE, "plot_loops.py"), os.path.join(a.work, r.id, "summary.json"),
                                "-o", fig(f"loops-series{r.meta['series']}-{tag}.png")], check=True,
                               capture_output=True)
    wp = fig("work_precision.png")
    subprocess.run([PY, os.path.join(HERE, "plot_work_precision.py"), os.path.join(bench_dir, "work_precision.csv"),
                    "-o", wp + ".tmp.png"], check=True, capture_output=True)
    os.replace(wp + ".tmp.png", wp)
    for f in os.listdir(figdir):
        if f.endswith(".png") and f not in made:
            os.remove(os.path.join(figdir, f))
    out = write_report(a, cfg, runs, results, a.report_dir, time.monotonic() - t0, started)
    print(f"wrote {out} and {len(made)} figures in {figdir} in {fmt_s(time.monotonic() - t0)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

