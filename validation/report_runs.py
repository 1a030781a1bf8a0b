"""The runs of the validation report: the scene edits, the cost model, the pool that runs
`thixodem run` processes with their resumable folders (validation/report.py drives it;
validation/README.md describes the folders, the resume rule and the cost model)."""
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

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PDEATHSIG = ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []


# Cost model of the estimates (--plan, and the ETA until runs of a kind have finished):
# particle-steps per core-second of a one-thread run of the paper's viscometer scene (the
# measurement: bench/RESULTS.md, "Validation report"). A flow table that spreads to a
# monolayer costs less per step (fewer contacts), so its estimate is an upper bound.
PARTICLE_STEPS_PER_CORE_S = 3.5e6


# ---- scene texts ---------------------------------------------------------------------------------
def toml_loads(text):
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
    d = toml_loads(out)
    for part in (table.split(".") if table else []):
        d = d[part]
    if d[key] != toml_loads(f"x = {value}")["x"]:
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


