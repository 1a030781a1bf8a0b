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
import concurrent.futures as cf
import datetime as dt
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import report_analysis as ra  # noqa: E402

PY = "/usr/bin/python3"
PDEATHSIG = ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []
SERIES = (1, 2, 3)

# ---- configurations ------------------------------------------------------------------------------
# Each: the flow-table and viscometer scenes (per series), the seeds of the flow table, the
# readings simulated in the DEM, the cap on each viscometer level's DEM window (None = the
# scene's), and the bench options. The estimates are in validation/README.md.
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
        "what": "the paper's scenes; the viscometer in the si reading only, each level's DEM window "
                "capped; the paper-table reading through the kinetics alone",
        "flow_scene": {s: f"scenes/paper/flowtable-series{s}.toml" for s in SERIES},
        "visc_scene": {s: f"scenes/paper/viscometer-series{s}.toml" for s in SERIES},
        "set_series": False,
        "visc_rest": None,  # the scenes' (the paper's test times)
        "seeds": 2,
        "readings": ["si/refloc"],
        "max_window_s": 0.3,
        "bench": ["--min-seconds", "0.005"],
    },
    "full": {
        "what": "the paper's scenes as they are: both unit readings in the DEM at every test time, "
                "three seeds of every flow table",
        "flow_scene": {s: f"scenes/paper/flowtable-series{s}.toml" for s in SERIES},
        "visc_scene": {s: f"scenes/paper/viscometer-series{s}.toml" for s in SERIES},
        "set_series": False,
        "visc_rest": None,
        "seeds": 3,
        "readings": ["si/refloc", "paper-table/refloc"],
        "max_window_s": None,
        "bench": [],
    },
}
ALL_READINGS = ["si/refloc", "paper-table/refloc", "si/eq12", "paper-table/eq12"]

# Cost model of the estimates (--plan, and the ETA until runs of a kind have finished):
# particle-steps per core-second of a one-thread run of the paper's viscometer scene (the
# measurement: bench/RESULTS.md, "Validation report"). A flow table that spreads to a
# monolayer costs less per step (fewer contacts), so its estimate is an upper bound.
PARTICLE_STEPS_PER_CORE_S = 3.5e6


# ---- scene texts ---------------------------------------------------------------------------------
def _toml_loads(text):
    import tomllib
    return tomllib.loads(text)


def set_scene_value(text, table, key, value, note):
    """The scene text with `key = value` in [table] ('' = the root), marked with a comment; the
    line replaced when present, else added at the table's top (the table appended if absent).
    Checked by parsing: the result holds the value."""
    lines = text.splitlines()
    header = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-]+)\s*\]")
    keyre = re.compile(r"^\s*" + re.escape(key) + r"\s*=")
    cur, start, hit = "", None, None
    if table == "":
        start = -1
    for i, line in enumerate(lines):
        m = header.match(line)
        if m:
            cur = m.group(1)
            if cur == table and start is None:
                start = i
            continue
        if cur == table and keyre.match(line) and hit is None:
            hit = i
    new = f"{key} = {value}   # validation/report.py: {note}"
    if hit is not None:
        old = lines[hit].split("=", 1)[1].split("#", 1)[0].strip()
        lines[hit] = f"{key} = {value}   # validation/report.py: {note} (the scene: {old})"
    elif start is not None:
        if table == "":  # before the first table
            first = next((i for i, l in enumerate(lines) if header.match(l)), len(lines))
            lines.insert(first, new)
        else:
            lines.insert(start + 1, new)
    else:
        lines += ["", f"[{table}]", new]
    out = "\n".join(lines) + "\n"
    d = _toml_loads(out)
    for part in (table.split(".") if table else []):
        d = d[part]
    if d[key] != _toml_loads(f"x = {value}")["x"]:
        raise RuntimeError(f"set_scene_value: {table}.{key} not set")
    return out


def toml_list(xs):
    return "[" + ", ".join(f"{x:g}" for x in xs) + "]"


# ---- the plan ------------------------------------------------------------------------------------
class Run:
    def __init__(self, rid, kind, src, text, meta, est_core_s):
        self.id, self.kind, self.src, self.text, self.meta = rid, kind, src, text, meta
        self.est_core_s = est_core_s
        self.status = "pending"  # pending | kept | running | done | failed | interrupted
        self.started = self.wall_s = None
        self.progress = ""
        self.exit_status = None


def estimate_core_s(scene):
    """A rough cost of a scene in core-seconds (docstring of PARTICLE_STEPS_PER_CORE_S): the DEM
    time it will simulate over a time step estimated from the walls and the density scale."""
    n = scene.get("sample", {}).get("particles", 5903 if scene["test"] == "viscometer" else 4378)
    S = scene.get("dem", {}).get("density_scale", 1.0)
    kw = scene.get("contact", {}).get("wall", {}).get("k_n_N_per_m", 2e6)
    # the steps the runs of bench/RESULTS.md took: 1.6e-5 s at walls 2e3 N/m, 8.0e-6 at 2e4,
    # 2.5e-6 at 2e5 (S = 1, Table 3's particles); the critical step grows as sqrt(S)
    step = (S ** 0.5) * min(1.6e-5, 8.04e-6 * (2e4 / kw) ** 0.5)
    settle = scene.get("settle", {})
    dem_s = min(settle.get("max_s", 3.0), max(settle.get("min_s", 0.2), 0.8))
    rests = scene.get("rest_min", [0, 10])
    if scene["test"] == "viscometer":
        pr = scene.get("protocol", {})
        st = pr.get("steady", {})
        rpm = pr.get("rpm", [0.5, 1, 2.5, 5, 10])
        levels = list(rpm) + list(rpm[-2::-1])
        ang = st.get("min_angle_deg", 5) + st.get("window_angle_deg", 10)
        cap = st.get("max_window_s", 4)
        ms = scene.get("coupling", {}).get("macro_step_s", 0.05)
        per_loop = sum(min(cap, max(ms, 1.3 * ang / (6.0 * r))) for r in levels)
        dem_s += per_loop * len(rests)
    else:
        cone = scene.get("cone", {})
        lift_mm = cone.get("lift_height_mm", 0) or 2.5 * cone.get("height_mm", 75)  # with the collar
        lift_s = lift_mm / cone.get("lift_speed_mm_per_s", 100)
        sp = scene.get("spread", {})
        drops = scene.get("drops", {})
        drop_s = drops.get("count", 0) * drops.get("period_s", 1)
        # the spread runs between min_s and max_s: the midpoint as the expectation
        dem_s += len(rests) * (lift_s + drop_s + 0.5 * (sp.get("min_s", 0.2) + sp.get("max_s", 4)))
    return dem_s / step * n / PARTICLE_STEPS_PER_CORE_S


def build_plan(cfg, a):
    runs = []
    for series in SERIES:
        src = cfg["flow_scene"][series]
        base = open(os.path.join(ROOT, src), encoding="utf-8").read()
        if cfg["set_series"]:
            base = set_scene_value(base, "", "series", str(series), "this mortar")
        for table, key, value, note in cfg.get("flow_overrides", []):
            base = set_scene_value(base, table, key, value, note)
        seed0 = int(_toml_loads(base).get("seed", 1))
        for k in range(a.seeds):
            text, seed = base, seed0 + k * cfg.get("seed_step", 1)
            if k:
                text = set_scene_value(text, "", "seed", str(seed), f"repeat {k + 1} of {a.seeds}")
            text = set_scene_value(text, "", "threads", str(a.threads), "the report's thread count per run")
            text = set_scene_value(text, "", "name", f'"flowtable-s{series}-seed{seed}"', "run id")
            runs.append(Run(f"flowtable-s{series}-seed{seed}", "flow-table", src, text,
                            {"series": series, "seed": seed}, estimate_core_s(_toml_loads(text))))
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
            sc = _toml_loads(text)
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
                            estimate_core_s(_toml_loads(text))))
    return runs


# ---- running -------------------------------------------------------------------------------------
class Runner:
    def __init__(self, a, runs):
        self.a, self.runs = a, runs
        self.lock = threading.Lock()
        self.procs = {}
        self.stopping = False
        self.t0 = time.monotonic()

    def sha(self, run):
        h = hashlib.sha256()
        h.update(run.text.encode())
        h.update(f"\nthreads={self.a.threads}\nbuild={self.a.version}".encode())
        return h.hexdigest()

    def record(self, d):
        p = os.path.join(d, "run.json")
        return json.load(open(p)) if os.path.exists(p) else None

    def write_record(self, d, rec):
        tmp = os.path.join(d, ".run.json.tmp")
        with open(tmp, "w") as f:
            json.dump(rec, f, indent=1)
        os.replace(tmp, os.path.join(d, "run.json"))

    def prepare(self, run):
        """Decide, for --resume, what to do with the run's folder: keep, restart or start anew."""
        d = os.path.join(self.a.work, run.id)
        run.dir = d
        rec = self.record(d)
        same = rec is not None and rec.get("scene_sha256") == self.sha(run)
        if self.a.resume and same and rec.get("status") == "done" and os.path.exists(os.path.join(d, "summary.json")):
            run.status, run.wall_s = "kept", rec.get("wall_s")
            return None
        if self.a.resume and same and self.has_checkpoint(run):
            return "restart"
        if os.path.exists(d):
            shutil.rmtree(d)
        os.makedirs(d)
        with open(os.path.join(d, "scene.toml"), "w", encoding="utf-8") as f:
            f.write(run.text)
        return "fresh"

    def has_checkpoint(self, run):
        d = run.dir
        if run.kind == "viscometer":
            return os.path.exists(os.path.join(d, "checkpoint.h5"))
        return any(os.path.exists(os.path.join(d, t, n)) for t in os.listdir(d) if t.startswith("rest-")
                   for n in ("checkpoint.h5", "outcome.json")) if os.path.isdir(d) else False

    def execute(self, run, mode):
        if self.stopping:
            run.status = "interrupted"
            return
        d = run.dir
        cmd = [self.a.thixodem, "run", os.path.join(d, "scene.toml"), "--threads", str(self.a.threads)]
        cmd += ["--restart", d] if mode == "restart" else ["-o", d]
        rec = {"id": run.id, "scene": run.src, "scene_sha256": self.sha(run), "threads": self.a.threads,
               "build": self.a.version, "command": cmd, "status": "running",
               "started": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
               "estimated_core_s": run.est_core_s}
        prev = self.record(d) if mode == "restart" else None
        rec["wall_s_before"] = (prev or {}).get("wall_s_total", 0.0)
        self.write_record(d, rec)
        run.status, run.started = "running", time.monotonic()
        # the command writes its log itself (no pipe through this process: a run outlives a
        # stalled or killed reader without SIGPIPE); progress_line reads the log's tail
        with open(os.path.join(d, "log.txt"), "a") as log:
            log.write(f"$ {' '.join(cmd)}\n")
            log.flush()
            # a session of its own (a Ctrl-C reaches it once, through stop()), and SIGTERM when
            # this process dies without passing a signal on (kill -9: util-linux setpriv's
            # parent-death signal, which exec keeps): no orphan keeps holding the folder
            p = subprocess.Popen(PDEATHSIG + cmd, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT,
                                 start_new_session=True)
            with self.lock:
                self.procs[run.id] = p
                if self.stopping:  # the signal came between the check above and the start
                    p.send_signal(signal.SIGTERM)
            rc = p.wait()
        with self.lock:
            self.procs.pop(run.id, None)
        rec["wall_s_total"] = rec["wall_s_before"] + time.monotonic() - run.started
        run.wall_s = rec["wall_s_total"]  # a continued run: its earlier invocations' time included
        rec["exit_status"] = run.exit_status = rc
        if rc == 0 and os.path.exists(os.path.join(d, "summary.json")):
            rec["status"], run.status = "done", "done"
            rec["wall_s"] = rec["wall_s_total"]
        elif rc in (130, 143) or self.stopping:
            rec["status"], run.status = "interrupted", "interrupted"
        else:
            rec["status"], run.status = "failed", "failed"
        rec["ended"] = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
        self.write_record(d, rec)
        self.event(f"{run.id}: {run.status} in {fmt_s(run.wall_s)} (exit {rc})")

    def stop(self, signum, _frame):
        if self.stopping:
            return
        self.stopping = True
        self.event(f"signal {signum}: stopping the runs (they write their checkpoints); "
                   "continue with --resume")
        with self.lock:
            for p in self.procs.values():
                try:
                    p.send_signal(signal.SIGTERM)
                except ProcessLookupError:
                    pass

    def eta(self):
        """The estimates of the runs left, scaled by measured / estimated of the finished runs of
        the same kind (else of any kind, else 1), over the jobs."""
        def ratio(rs):
            return sum(r.wall_s for r in rs) * self.a.threads / sum(r.est_core_s for r in rs) if rs else None
        done = [r for r in self.runs if r.status == "done"]
        any_kind = ratio(done) or 1.0
        by_kind = {k: ratio([r for r in done if r.kind == k]) or any_kind for k in ("flow-table", "viscometer")}
        left = 0.0
        now = time.monotonic()
        for r in self.runs:
            if r.status == "pending":
                left += r.est_core_s * by_kind[r.kind] / self.a.threads
            elif r.status == "running":
                left += max(0.0, r.est_core_s * by_kind[r.kind] / self.a.threads - (now - r.started))
        return left / max(1, self.a.jobs)

    def event(self, msg):
        print(f"[report {fmt_s(time.monotonic() - self.t0)}] {msg}", file=sys.stderr, flush=True)

    @staticmethod
    def log_progress(run):
        """The run's last progress mark in its log: the viscometer's "[k/N levels", the flow
        table's "rest T min"."""
        try:
            with open(os.path.join(run.dir, "log.txt"), "rb") as f:
                f.seek(0, os.SEEK_END)
                f.seek(max(0, f.tell() - 4096))
                tail = f.read().decode("utf-8", "replace")
        except OSError:
            return ""
        m = re.findall(r"\[(\d+)/(\d+) levels", tail)
        if m:
            return f"level {m[-1][0]}/{m[-1][1]}"
        m = re.findall(r"^rest ([0-9.]+) min, (\w+) t = ([0-9.e+-]+) s", tail, re.M)
        return f"rest {m[-1][0]} min, {m[-1][1]} {float(m[-1][2]):.2f} s" if m else ""

    def progress_line(self):
        for r in self.runs:
            if r.status == "running":
                r.progress = self.log_progress(r)
        n = len(self.runs)
        fin = sum(r.status in ("done", "kept", "failed") for r in self.runs)
        running = ", ".join(f"{r.id} {r.progress}".strip() for r in self.runs if r.status == "running")
        self.event(f"{fin}/{n} runs finished; running: {running or '-'}; ETA {fmt_s(self.eta())}")

    def run_all(self):
        todo = []
        for r in self.runs:
            mode = self.prepare(r)
            if mode:
                todo.append((r, mode))
        kept = len(self.runs) - len(todo)
        self.event(f"{len(self.runs)} runs, {kept} kept from an earlier invocation, {len(todo)} to run, "
                   f"{self.a.jobs} at a time with {self.a.threads} thread(s) each; estimate "
                   f"{fmt_s(sum(r.est_core_s for r, _ in todo) / (self.a.jobs * self.a.threads))}")
        old = {s: signal.signal(s, self.stop) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            with cf.ThreadPoolExecutor(max_workers=self.a.jobs) as pool:
                futs = [pool.submit(self.execute, r, m) for r, m in todo]
                last = time.monotonic()
                while not all(f.done() for f in futs):
                    time.sleep(0.2)
                    if time.monotonic() - last > self.a.progress_s:
                        self.progress_line()
                        last = time.monotonic()
                for f in futs:
                    f.result()
        finally:
            for s, h in old.items():
                signal.signal(s, h)
        return not self.stopping and all(r.status in ("done", "kept") for r in self.runs)


def fmt_s(s):
    if s is None:
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else (f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s")


def run_json(cmd, ok=(0,)):
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if p.returncode not in ok:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return json.loads(p.stdout), p.returncode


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


def kinetics_indicator_checks(ind):
    rows = ind["rows"]
    out = []
    grows = all(all(b["k_nt"] > a["k_nt"] for a, b in zip(rs, rs[1:]))
                for rs in ([r for r in rows if r["series"] == s] for s in SERIES))
    out.append(("k_nt at the test's start grows with rest time (each series)", grows))
    at10 = {r["series"]: r["k_nt"] for r in rows if abs(r["t0_min"] - 10) < 1e-9}
    if len(at10) == 3:
        out.append(("k_nt at 10 min: series 1 > 2 > 3", at10[1] > at10[2] > at10[3]))
    out.append(("the loop's shearing leaves less flocculated structure than the same time at rest "
                "(the down curve's sample weaker than the up curve's)",
                all(r["x_f_after"] < r["x_f_still"] for r in rows)))
    return out


# ---- figures -------------------------------------------------------------------------------------
def plot_flowtable_bars(ft_rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 4.5), dpi=120)
    w = 0.2
    for i, rest in enumerate((0.0, 10.0)):
        rs = {r["series"]: r for r in ft_rows if r["rest_min"] == rest}
        for j, series in enumerate(SERIES):
            x = j + (i - 0.5) * 2.2 * w
            e = ra.table1_value(series, rest)
            r = rs.get(series)
            ax.bar(x - w / 2, e, w, color="#9cc3e6" if i == 0 else "#3b7dd8", edgecolor="black", lw=0.5,
                   label=f"Table 1, {rest:g} min" if j == 0 else None)
            ax.add_patch(matplotlib.patches.Rectangle((x - w, e * 0.95), w, e * 0.1, color="green", alpha=0.15,
                                                      label="±5 % of Table 1" if i == j == 0 else None))
            if r:
                ax.bar(x + w / 2, r["mean_mm"], w, yerr=r["sd_mm"] or 0, capsize=3,
                       color="#f4b183" if i == 0 else "#c55a11", edgecolor="black", lw=0.5,
                       label=f"simulated mean ± sd, {rest:g} min" if j == 0 else None)
                ax.plot([x + w / 2] * len(r["diameters_mm"]), r["diameters_mm"], "k.", ms=4,
                        label="one seed" if i == j == 0 else None)
    ax.set_xticks(range(3))
    ax.set_xticklabels([f"series {s}" for s in SERIES])
    ax.set_ylabel("final flow diameter (mm)")
    ax.set_title("Flow table: simulated against Table 1")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save(fig, path)


def plot_loop_areas(visc, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(visc), figsize=(5.5 * len(visc), 4.2), dpi=120, squeeze=False)
    for ax, (reading, sums) in zip(axes[0], visc.items()):
        for s in sums:
            loops = sorted(s["loops"], key=lambda l: l["rest_min"])
            ax.plot([l["rest_min"] for l in loops], [l["loop_area_grids"] for l in loops], "o-",
                    label=f"series {s['series']}")
        ax.axhline(0, color="grey", lw=0.6)
        ax.set_xlabel("rest time (min)")
        ax.set_ylabel("loop area A_u - A_d (grids of 25 µN·m·rpm)")
        ax.set_title(f"loop areas, {reading} (cf. Fig. 10)", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)


def save(fig, path):
    import matplotlib.pyplot as plt
    tmp = path + ".tmp.png"
    fig.savefig(tmp, format="png")
    plt.close(fig)
    os.replace(tmp, path)


# ---- the report ------------------------------------------------------------------------------------
def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(out)


def case_label(c):
    label = "series " + str(c["series"]) if c.get("series") else ""
    if "rest_min" in c:
        label += f", {c['rest_min']:g} min"
    return label + ": " if label else ""


def shown_path(p):
    """A path relative to the source tree when it lies inside it, else absolute."""
    r = os.path.relpath(p, ROOT)
    return p if r.startswith("..") else r


def e2(x):
    """A JSON number or null (nan in the bench's CSV: no reference applies)."""
    return "–" if x is None or x != x else f"{x:.2e}"


def g(x, p=4):
    return "–" if x is None else f"{x:.{p}g}"


def scene_list(by_series):
    """The scenes of the three series as text: one name when they share it."""
    names = list(dict.fromkeys(by_series[s] for s in SERIES))
    return f"`{names[0]}` for every series" if len(names) == 1 else ", ".join(f"`{n}`" for n in names)


def scene_windows(cfg):
    """The viscometer scenes' own max_window_s, as text ("3" or "3, 4")."""
    w = [_toml_loads(open(os.path.join(ROOT, cfg["visc_scene"][s]), encoding="utf-8").read())
         .get("protocol", {}).get("steady", {}).get("max_window_s", 4) for s in SERIES]
    return ", ".join(f"{x:g}" for x in dict.fromkeys(w))


def params_table(params):
    rows = []
    for p in params:
        vals = [p["values"].get(s, "–") for s in SERIES]
        srcs = list(dict.fromkeys(p["sources"].get(s, "") for s in SERIES))
        rows.append([f"`{p['key']}`"] + [f"`{v}`" for v in vals] + [" / ".join(x for x in srcs if x) or "–"])
    return md_table(["key", "series 1", "series 2", "series 3", "source"], rows)


def write_report(a, cfg, runs, results, report_dir, wall_s, started):
    L = []
    ft_rows, ft_trends = results["flow_rows"], results["flow_trends"]
    visc, trends = results["visc"], results["trends"]
    kept = [r for r in runs if r.status == "kept"]
    L.append("# Validation report: thixodem against Li, Cao & Guo\n")
    L.append(f"Generated by `/usr/bin/python3 validation/report.py {' '.join(a.argv)}` "
             f"on {started} UTC, build `{a.version}`.\n")
    L.append(f"**Run time: {fmt_s(wall_s)}** wall clock for this invocation "
             f"({a.jobs} run(s) at a time, {a.threads} DEM thread(s) each, a process pool of `thixodem run` "
             f"processes, no MPI ranks; {os.cpu_count()} cores)"
             + (f"; {len(kept)} of {len(runs)} runs kept from an earlier invocation (`--resume`), their own wall "
                f"clock {fmt_s(sum(r.wall_s or 0 for r in kept))}" if kept else "") + ".\n")
    L.append(f"**Configuration `{a.config}`**: {cfg['what']}. What ran:\n")
    if a.config == "quick":
        L.append("> **Not a validation**: the quick configuration runs 300-particle example scenes in a "
                 "half-size cone and a 40 mm beaker; its diameters and torques are not comparable with the "
                 "paper's. It checks that the report is produced.\n")
    seeds = sorted({r.meta["seed"] for r in runs if r.kind == "flow-table"})
    L.append(f"- flow table: {scene_list(cfg['flow_scene'])}"
             f"{' (series set per mortar)' if cfg['set_series'] else ''}, the scenes' test times, "
             f"{a.seeds} seed(s) each ({', '.join(map(str, seeds))}: the scene's own first)"
             + "".join(f"; **reduced**: `[{t}] {k} = {v}` ({n})" for t, k, v, n in cfg.get("flow_overrides", []))
             + ";")
    vr = "the scenes' test times (the paper's)" if not cfg["visc_rest"] else \
        "test times " + "; ".join(f"series {s}: {toml_list(cfg['visc_rest'][s])} min" for s in SERIES)
    L.append(f"- viscometer: {scene_list(cfg['visc_scene'])}, {vr}, readings in the DEM: "
             f"{', '.join(a.readings) or 'none'}"
             + (f"; **reduced**: each level's DEM window capped at `[protocol.steady] max_window_s = "
                f"{a.max_window_s:g}` s (the scenes: {scene_windows(cfg)} s)" if a.max_window_s else "") + ";")
    if results["kin_only"]:
        L.append(f"- kinetics only (no DEM): {', '.join(k['reading'] for k in results['kin_only'])};")
    L.append("- `thixodem verify eq12 --json`; `thixodem bench kinetics --json "
             + " ".join(cfg["bench"]) + "`.")
    L.append("\nEvery run's folder (scene as run, `run.json`, log, outputs) is under "
             f"`{shown_path(a.work)}/`. Runs and their wall clock:\n")
    L.append(md_table(["run", "scene", "status", "wall (all its invocations)", "estimate (core-s)"],
                      [[r.id, r.src, r.status, fmt_s(r.wall_s), f"{r.est_core_s:.0f}"] for r in runs]))

    # ---- summary: the two targets, decided from the sections below
    L.append("\n## Summary\n")
    bad = [r.id for r in runs if r.status not in ("done", "kept")]
    if bad:
        L.append(f"- **Runs failed: {', '.join(bad)}**; the numbers below are without them (section 5).")
    judged = [r for r in ft_rows if r.get("table1_mm") is not None]
    met = [r for r in judged if r["within_target"]]
    L.append(f"- **Flow diameters within ±{100 * ra.TARGET_REL:.0f} % of Table 1** (mean over {a.seeds} seed(s)): "
             f"{len(met)} of {len(judged)} (series, test time)"
             + (f"; every seed within it: {sum(1 for r in judged if r['all_seeds_within_target'])} of {len(judged)}"
                if a.seeds > 1 else "; one seed per test: the noise is not measured (`--seeds`)") + ".")
    unresolved = [r for r in judged if r.get("target_resolved") is False]
    if unresolved:
        L.append(f"- The seeds scatter by more than half the ±5 % band in {len(unresolved)} of {len(judged)} cases "
                 "(section 1): there the target is inside the noise.")
    calibrated = [p["key"] for p in results["flow_params"] if any(
        "calibrated by" in src for src in p["sources"].values())]
    L.append("- Flow-table scenes: " + (f"keys set by `thixodem calibrate`: {', '.join(f'`{k}`' for k in calibrated)}."
                                        if calibrated else "no key is marked `calibrated by thixodem calibrate`."))
    comb = results["combined"]
    repro = [c for c in comb if c["overall"] == ra.REPRODUCED]
    L.append(f"- **The paper's viscometer trends reproduced under at least one reading**: {len(repro)} of {len(comb)}"
             + (": " + "; ".join(f"{c['trend']} ({', '.join(c['reproduced_under'])})" for c in repro) if repro else "")
             + f" (readings run in the DEM: {', '.join(visc) or 'none'}).")
    ftr = [t for t in ft_trends if t["status"] != ra.NOT_RUN]
    L.append(f"- Table 1's orderings reproduced by the simulated means: "
             f"{sum(1 for t in ftr if t['status'] == ra.REPRODUCED)} of {len(ftr)}.")
    L.append(f"- Eq 12 verification: {'pass' if results['eq12']['pass'] else 'FAIL'}.")

    # ---- Table 1
    L.append("\n## 1. Flow table against Table 1\n")
    L.append(f"Table 1: {ra.TABLE1_SOURCE}. Relative error (s − e)/e of the mean over the seeds "
             f"(the paper's definition, Fig. 10); target ±{100 * ra.TARGET_REL:.0f} %; noise = the seeds' "
             "standard deviation as a fraction of Table 1, the target resolved when ±5 % ≥ 2 × noise.\n")
    L.append("![flow table](figures/flowtable-table1.png)\n")
    rows = []
    for r in ft_rows:
        rows.append([r["series"], f"{r['rest_min']:g}", g(r["table1_mm"]),
                     ", ".join(f"{d:.1f}" for d in r["diameters_mm"]), f"{r['mean_mm']:.1f}",
                     g(r["sd_mm"], 3), ra.fmt_pct(r.get("rel_error_mean")),
                     ", ".join(ra.fmt_pct(e) for e in r.get("rel_errors", [])),
                     "yes" if r.get("within_target") else "**no**", ra.fmt_pct(r.get("noise_rel")),
                     {None: "–", True: "yes", False: "no"}[r.get("target_resolved")],
                     "/".join("yes" if c else "NO" for c in r["came_to_rest"])])
    L.append(md_table(["series", "rest (min)", "Table 1 (mm)", "simulated per seed (mm)", "mean", "sd",
                       "error of mean", "error per seed", "within ±5 %", "noise", "±5 % resolved",
                       "came to rest"], rows))
    L.append("\nTable 1's orderings on the simulated means:\n")
    L += [f"- {t['trend']}: **{t['status']}** ({', '.join(g(v) for v in t['values'])} mm)" for t in ft_trends]
    L.append("\n### Parameters of the flow-table runs and their sources\n")
    L.append("Every key of the scenes as run (the first seed's; the report's own settings are marked "
             "`validation/report.py: …`), the source as the scene's comment says it (a `calibrated by` "
             "line is the calibration's); keys not listed take their series' defaults (Tables 2–4, "
             "docs/COUPLING.md §6 and §8.4).\n")
    L.append(params_table(results["flow_params"]))

    # ---- viscometer
    L.append("\n## 2. Viscometer loops (Figs 7–10)\n")
    L.append("Torque per level (µN·m; the level's steady mean ± its samples' spread; `*` not steady "
             "within its DEM window), loop areas A_u − A_d in µN·m·rpm and in the paper's grids of "
             "50 µN·m × 0.5 rpm (§3.3).\n")
    for reading, sums in visc.items():
        L.append(f"### Reading {reading}\n")
        L.append(f"![loop areas](figures/loop-areas-{reading.replace('/', '-')}.png)\n")
        for s in sums:
            L.append(f"**Series {s['series']}** (`{s['name']}`, {s['particles']} particles, wall "
                     f"{fmt_s(s.get('wall_s'))}): ![loops](figures/loops-series{s['series']}-"
                     f"{reading.replace('/', '-')}.png)\n")
            loops = sorted(s["loops"], key=lambda l: l["rest_min"])
            hdr = ["rpm", "direction"] + [f"{l['rest_min']:g} min" for l in loops]
            keys = [(lv["rpm"], lv["direction"]) for lv in loops[0]["levels"]]
            rows = []
            for rpm, dirn in keys:
                row = [f"{rpm:g}", dirn]
                for l in loops:
                    lv = next((x for x in l["levels"] if x["rpm"] == rpm and x["direction"] == dirn), None)
                    row.append("–" if lv is None else
                               f"{lv['torque_Nm'] * 1e6:.0f} ± {lv['torque_std_Nm'] * 1e6:.0f}"
                               + ("" if lv["steady"] else " *"))
                rows.append(row)
            rows.append(["A_u − A_d", "µN·m·rpm"] + [f"{l['loop_area_Nm_rpm'] * 1e6:.0f}" for l in loops])
            rows.append(["A_u − A_d", "grids"] + [f"{l['loop_area_grids']:.1f}" for l in loops])
            L.append(md_table(hdr, rows) + "\n")
        L.append(f"Trends, reading {reading}:\n")
        for t in trends[reading]:
            L.append(f"- {t['trend']}: **{t['status']}**")
            L += [f"  - {case_label(c)}{'holds' if c['holds'] else 'does not hold'} ({c['detail']})"
                  for c in t["cases"]]
        L.append("")
    L.append("### Parameters of the viscometer runs and their sources\n")
    L.append("As for the flow table; the readings (`units`, `shear_model`) and the window cap of this "
             "configuration are marked in the scenes as run (`validation/report.py: ...`); the table shows "
             "the first reading's.\n")
    L.append(params_table(results["visc_params"]) + "\n")
    for ind in results["kin_only"]:
        L.append(f"### Reading {ind['reading']}: the kinetics alone (not run in the DEM)\n")
        model = "population ODE with reflocculation" if ind["reading"].endswith("refloc") else "Eq 12 exact"
        L.append(f"The rest state at each test time, x_f after the loop's {ind['tstar_s']:g} s of shear at "
                 f"its mean 2ω = {ind['shear_rate_per_s']:.3f} 1/s and x_f at rest at the loop's end "
                 f"(`thixodem kinetics point`; {model}). These are "
                 "indicators of the structure the DEM would see, not the torque trends: the trends above "
                 "are marked for this reading only when its DEM runs are in the configuration.\n")
        L.append(md_table(["series", "t0 (min)", "x_h", "x_f at t0", "k_nt at t0 (N/m)", "x_f after the loop",
                           "x_f at rest at the loop's end", "a clamp acted"],
                          [[r["series"], f"{r['t0_min']:g}", f"{r['x_h']:.4f}", f"{r['x_f']:.4f}", f"{r['k_nt']:.1f}",
                            f"{r['x_f_after']:.4f}", f"{r['x_f_still']:.4f}", "yes" if r["clamped"] else "no"]
                           for r in ind["rows"]]))
        L.append("")
        L += [f"- {name}: {'holds' if ok else 'does not hold'}" for name, ok in kinetics_indicator_checks(ind)]
        L.append("")
    L.append("### The paper's trends, over the readings run\n")
    L.append(md_table(["trend (paper §3.3, Fig. 10)"] + list(visc) + ["reproduced under"],
                      [[c["trend"]] + [c["by_reading"][r] for r in visc] +
                       [", ".join(c["reproduced_under"]) or "**none**"] for c in comb]))

    # ---- Eq 12 and the kinetics bench
    v = results["eq12"]
    L.append("\n## 3. Eq 12 verification (`thixodem verify eq12 --json`)\n")
    L.append(f"Result: **{'pass' if v['pass'] else 'FAIL'}** over {v['grid']['points']} points "
             f"(series × t0 {v['grid']['t0_min']} min × t* {v['grid']['tstar_s']} s × γ̇ "
             f"{v['grid']['shear_rate_per_s']} 1/s × readings); tolerances: quadrature vs exact "
             f"{v['tolerances']['quadrature_vs_exact']:g}, CVODE vs exact {v['tolerances']['cvode_vs_exact']:g}, "
             f"initial condition {v['tolerances']['initial_condition']:g}."
             + ("" if v["pass"] else " Failures: " + "; ".join(v["failures"])) + "\n")
    rows = []
    for rd in v["readings"]:
        for k in ("quadrature_vs_exact", "cvode_vs_exact", "quadrature_vs_cvode", "printed_vs_exact",
                  "initial_condition_exact", "initial_condition_printed"):
            x = rd[k]
            where = (f"series {x['series']}, t0 {x['t0_min']:g} min, t* {x['tstar_s']:g} s, "
                     f"γ̇ {x['shear_rate_per_s']:g} 1/s")
            rows.append([rd["units"], k.replace("_", " "), f"{x['value']:.3e}", where])
    L.append(md_table(["reading", "max deviation", "value", "where"], rows))
    L.append("\nThe audit's named checks:\n")
    L.append(md_table(["check", "expected", "found", "tolerance", "pass"],
                      [[c["name"], f"{c['expected']:.6g}", f"{c['found']:.6g}", f"{c['tolerance']:g}",
                        "yes" if c["pass"] else "**no**"] for c in v["audit_checks"]]))
    b = results["bench"]
    L.append("\n## 4. Kinetics work–precision (`thixodem bench kinetics --json`)\n")
    L.append(f"Schedule: the 10-segment viscometer protocol of series {b['series']} (docs/CLI.md). Timings on "
             "this machine at this invocation's start, before its DEM runs (other processes' load "
             "included).\n")
    L.append("![work-precision](figures/work_precision.png)\n")
    L.append(md_table(["method", "rtol", "max error", "error vs exact rest", "µs / prediction", "steps", "RHS", "Jac"],
                      [[r["method"], f"{r['rtol']:.0e}" if r["rtol"] else "–", e2(r["max_error"]),
                        e2(r["error_vs_exact_rest"]), f"{r['us_per_prediction']:.2f}", r["steps"],
                        r["rhs_evals"], r["jac_evals"]] for r in b["rows"]]))
    t = b["target"]
    L.append(f"\nSpeed target (rtol {t['rtol']:g}: < {t['max_us_per_prediction']:g} µs per prediction, error < "
             f"{t['max_error']:g}): " + ", ".join(f"{m['method']} {'met' if m['met'] else 'not met'} "
                                                   f"({m['us_per_prediction']:.1f} µs)" for m in t["methods"]) + ".\n")

    # ---- deviations
    L.append("## 5. Known deviations from the paper and their causes\n")
    L.append("### Found in this invocation's numbers\n")
    dev = [f"Run {r.id} failed (exit {r.exit_status}; its log: `{shown_path(os.path.join(a.work, r.id, 'log.txt'))}`): "
           "the tables above lack it." for r in runs if r.status not in ("done", "kept")]
    for r in ft_rows:
        if r.get("table1_mm") is not None and not r["within_target"]:
            dev.append(f"Flow table series {r['series']}, {r['rest_min']:g} min: mean {r['mean_mm']:.1f} mm against "
                       f"Table 1's {r['table1_mm']:g} mm ({ra.fmt_pct(r['rel_error_mean'])}), outside ±5 %.")
        elif r.get("table1_mm") is not None and not r["all_seeds_within_target"]:
            dev.append(f"Flow table series {r['series']}, {r['rest_min']:g} min: the mean is within ±5 % but "
                       f"seeds are not ({', '.join(ra.fmt_pct(e) for e in r['rel_errors'])}).")
        if r.get("target_resolved") is False:
            dev.append(f"Flow table series {r['series']}, {r['rest_min']:g} min: the seeds scatter by "
                       f"{ra.fmt_pct(r['noise_rel'])} of Table 1, so ±5 % is inside the noise.")
        if not all(r["came_to_rest"]):
            dev.append(f"Flow table series {r['series']}, {r['rest_min']:g} min: "
                       f"{r['came_to_rest'].count(False)} of {len(r['came_to_rest'])} seeds did not come to rest "
                       "within `[spread] max_s`; their diameter is the one at max_s.")
    dev += [f"Flow table: {t['trend']}: not reproduced." for t in ft_trends if t["status"] == ra.NOT_REPRODUCED]
    for c in comb:
        if c["overall"] != ra.REPRODUCED:
            dev.append(f"Viscometer: {c['trend']}: {c['overall']} under every reading run "
                       f"({', '.join(f'{k}: {s}' for k, s in c['by_reading'].items())}).")
    for reading, sums in visc.items():
        for s in sums:
            n = sum(1 for l in s["loops"] for lv in l["levels"])
            ns = sum(1 for l in s["loops"] for lv in l["levels"] if not lv["steady"])
            if ns:
                dev.append(f"Viscometer series {s['series']}, {reading}: {ns} of {n} levels not steady within their "
                           "DEM window (their torque is the last window's mean).")
    if not v["pass"]:
        dev.append("Eq 12 verification failed: " + "; ".join(v["failures"]))
    dev += [f"Kinetics bench: {m['method']} misses the speed target ({m['us_per_prediction']:.1f} µs)"
            for m in t["methods"] if not m["met"]]
    if a.max_window_s:
        dev.append(f"Reduced for time in this configuration: each viscometer level's DEM window is at most "
                   f"{a.max_window_s:g} s (the scenes: {scene_windows(cfg)} s), so slow levels end unsteady "
                   "sooner and their torque is the mean of a shorter transient (the window bias below).")
    L += [f"- {d}" for d in dev] or ["- none"]
    L.append("\n### Modelling causes (docs/COUPLING.md §7–§8, bench/RESULTS.md)\n")
    kw = sorted({p["values"][s] for p in results["flow_params"] + results["visc_params"]
                 if p["key"] == "contact.wall.k_n_N_per_m" for s in p["values"]})
    L += [
        "- **DEM window bias.** A level's torque is the mean of a short window (default 10° of rotation after 5°); "
        "after a rest the torque falls for the first 60–90° of rotation and fluctuates by about ±12 % after it, "
        "so the windowed torques read 10–23 % above the mean over 120–150° at 10 rpm (two seeds measured), and "
        "the bias is not the same at every rest time: it can reverse the small differences the trends compare "
        "(docs/COUPLING.md §7, bench/RESULTS.md \"The converged reference\"). About 90° per level would be "
        "needed for 5 %, which costs hours per loop here.",
        f"- **Wall stiffness.** The scenes' walls are k_n = {', '.join(kw)} N/m instead of Table 3's 2e6 N/m "
        "(whose critical step is about 1 µs); measured on one packing, 2e3 → 2e5 N/m moves the torque by "
        "0.5–5 %, inside the packing spread (§7).",
        "- **Packing noise.** Three packings (seeds) of the same viscometer scene give torques 15 % apart; the "
        "loops here are one packing's per series and reading, so differences between series of that order are "
        "not resolved.",
        "- **Bonds of Table 4 carry no torque.** A parallel bond of R̄ = 0.75 mm fails in shear after 23 nm of "
        "slip: 78–97 % of the bonds break in every macro step and are re-made; the torque is the bed's contact "
        "friction, and the rest time acts through the clumps (Eq 13) only (§7).",
        "- **Torque scale.** The simulated torques are 10–50 × the paper's 50 µN·m grid: a frictional bed of "
        "3–6 mm spheres under gravity read by a 34.9 mm disc 25 mm deep (physics-audit §E); the grid counts are "
        "the paper's unit applied to these torques.",
        "- **The filling collar.** With radii 1.5–3.0 mm the paper's 4378 particles hold 1.5 × the cone's "
        "volume of solid; the cone carries a collar of its top diameter and the sample stands in both, so the "
        "spread comes from more solid than the cone holds (§8.1).",
        "- **The radii reading.** Table 3's sizes are read as radii (physics-audit convention 5; §3.2 says "
        "diameters, which would give 29 cm³ of solid for a 261 cm³ cone); neither reading fits the paper's "
        "counts.",
        "- **No rolling resistance.** Spheres on a flat frictional table roll without end; the deposit's edge "
        "sheds strays (counted, not measured; §8.2, §8.5).",
        "- **Unit readings.** `si` is audit convention 1; `paper-table` the paper's table units "
        "(docs/KINETICS.md): the trends are marked per reading, and a trend counts as reproduced when one "
        "reading reproduces it.",
    ]
    text = "\n".join(L) + "\n"
    out = os.path.join(report_dir, "REPORT.md")
    tmp = os.path.join(report_dir, f".REPORT.md.tmp.{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, out)
    return out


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
        sc = _toml_loads(open(os.path.join(ROOT, cfg["visc_scene"][s]), encoding="utf-8").read())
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
