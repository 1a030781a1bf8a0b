"""The validation report's numbers: pure functions of summary.json contents and scene texts.

No file, process or plotting here (validation/report.py does that), so that
tests/validation/test_report_analysis.py can check every rule on synthetic summaries against
values worked out by hand. The rules, as the report states them:

* Table 1 (paper §3.1): the mean final flow diameter of three tests, right after mixing and
  after 10 min of rest. A simulated (series, rest time) is compared by the mean over its seeds;
  relative error (s - e) / e, the paper's own definition for Fig. 10. Within target when
  |mean error| <= 5 %; the noise is the seeds' sample standard deviation as a fraction of the
  Table 1 value, and the 5 % band is resolved when it is at least twice that noise.
* The viscometer trends (paper §3.3, Figs 7-10), per reading (units, shear model):
  1. the loop area grows with rest time, strictly, for every series;
  2. at 10 min of rest the loop areas order series 1 > 2 > 3;
  3. the torque at a given speed of the up curve rises with rest time, at every speed and every
     step from one test time to the next;
  4. the up curve lies above the down curve: every loop's area A_u - A_d is positive (the
     speed-by-speed count is reported beside it).
  A trend is "reproduced" only when its rule holds for every case it covers; "not run" when the
  runs do not cover it (fewer than two test times, a series missing).
"""
import math
import re
import statistics

# Table 1 of the paper: mean flow diameters (mm), series -> {rest min: diameter}.
TABLE1_MM = {1: {0.0: 210.0, 10.0: 135.0}, 2: {0.0: 253.0, 10.0: 182.0}, 3: {0.0: 265.0, 10.0: 205.0}}
TABLE1_SOURCE = "Li, Cao & Guo, Table 1 (mean of three flow table tests per mortar)"
TARGET_REL = 0.05  # the target: every flow diameter within +-5 % of Table 1

REPRODUCED, NOT_REPRODUCED, NOT_RUN = "reproduced", "not reproduced", "not run"
SERIES = (1, 2, 3)


def relative_error(simulated, experimental):
    """(s - e) / e, as the paper defines the error of Fig. 10."""
    if experimental == 0:
        raise ValueError("relative error against an experimental value of 0")
    return (simulated - experimental) / experimental


def table1_value(series, rest_min):
    for t, d in TABLE1_MM.get(series, {}).items():
        if abs(t - rest_min) < 1e-9:
            return d
    return None


def flow_table_rows(runs):
    """runs: list of (seed, summary dict of a flow-table run). One row per (series, rest time):
    the seeds' diameters and their statistics against Table 1."""
    by_key = {}
    for seed, s in runs:
        for t in s["tests"]:
            by_key.setdefault((s["series"], float(t["rest_min"])), []).append((seed, t))
    rows = []
    for (series, rest), items in sorted(by_key.items()):
        items.sort(key=lambda x: x[0])
        d = [t["spread_diameter_mm"] for _, t in items]
        mean = statistics.fmean(d)
        sd = statistics.stdev(d) if len(d) > 1 else None
        e = table1_value(series, rest)
        row = {
            "series": series, "rest_min": rest, "seeds": [sd_ for sd_, _ in items], "diameters_mm": d,
            "came_to_rest": [bool(t.get("came_to_rest")) for _, t in items],
            "strays": [t.get("strays") for _, t in items],
            "mean_mm": mean, "sd_mm": sd, "min_mm": min(d), "max_mm": max(d), "table1_mm": e,
        }
        if e is not None:
            row["rel_error_mean"] = relative_error(mean, e)
            row["rel_errors"] = [relative_error(x, e) for x in d]
            row["within_target"] = abs(row["rel_error_mean"]) <= TARGET_REL
            row["all_seeds_within_target"] = all(abs(x) <= TARGET_REL for x in row["rel_errors"])
            row["noise_rel"] = None if sd is None else sd / e
            # the +-5 % band means something only if the seeds scatter by less than half of it
            row["target_resolved"] = None if sd is None else TARGET_REL >= 2.0 * sd / e
        rows.append(row)
    return rows


def flow_table_trends(rows):
    """Table 1's own orderings, checked on the simulated means: the spread falls with rest (per
    series), and grows from series 1 to 3 (per test time)."""
    mean = {(r["series"], r["rest_min"]): r["mean_mm"] for r in rows}
    out = []
    for series in sorted({k[0] for k in mean}):
        a, b = mean.get((series, 0.0)), mean.get((series, 10.0))
        status = NOT_RUN if a is None or b is None else (REPRODUCED if b < a else NOT_REPRODUCED)
        out.append({"trend": f"series {series}: the spread after 10 min is smaller than right after mixing",
                    "status": status, "values": [a, b]})
    for rest in (0.0, 10.0):
        v = [mean.get((s, rest)) for s in (1, 2, 3)]
        status = NOT_RUN if None in v else (REPRODUCED if v[0] < v[1] < v[2] else NOT_REPRODUCED)
        out.append({"trend": f"rest {rest:g} min: spread of series 1 < 2 < 3", "status": status, "values": v})
    return out


def level_torques(loop, direction):
    """{rpm: torque_Nm} of a loop's up or down curve."""
    return {lv["rpm"]: lv["torque_Nm"] for lv in loop["levels"] if lv["direction"] == direction}


def level_errors(loop, direction):
    """{rpm: torque_sem_Nm} of a loop's up or down curve, for the levels that carry one (a
    standard error by batch means: docs/COUPLING.md §4; None where the window was too short)."""
    return {lv["rpm"]: lv["torque_sem_Nm"] for lv in loop["levels"]
            if lv["direction"] == direction and lv.get("torque_sem_Nm") is not None}


def resolved_above(a, b, se_a, se_b):
    """a exceeds b by more than two standard errors of the difference (independent errors)."""
    return a - b > 2.0 * math.hypot(se_a, se_b)


def resolution_note(above, compared):
    """'; k of m by more than 2 standard errors' when m comparisons carried error bars, else ''."""
    return f"; {above} of {compared} by more than 2 standard errors" if compared else ""


def viscometer_trends(summaries):
    """summaries: the viscometer summary.json dicts of ONE reading (one per series). Returns the
    four trends of the module docstring, each {trend, status, detail, cases}."""
    by_series = {s["series"]: sorted(s["loops"], key=lambda l: l["rest_min"]) for s in summaries}
    out = []

    # 1. loop area grows with rest time, per series
    cases, ok = [], True
    for series, loops in sorted(by_series.items()):
        if len(loops) < 2:
            continue
        areas = [l["loop_area_Nm_rpm"] for l in loops]
        holds = all(b > a for a, b in zip(areas, areas[1:]))
        ok &= holds
        detail = ", ".join(f"{l['rest_min']:g} min: {l['loop_area_grids']:.1f}" for l in loops) + " grids"
        cases.append({"series": series, "holds": holds, "detail": detail})
    out.append({"trend": "loop area grows with rest time (each series)",
                "status": NOT_RUN if not cases else (REPRODUCED if ok else NOT_REPRODUCED), "cases": cases})

    # 2. series 1 > 2 > 3 at 10 min
    at10 = {}
    for series, loops in by_series.items():
        for l in loops:
            if abs(l["rest_min"] - 10.0) < 1e-9:
                at10[series] = l["loop_area_Nm_rpm"]
    if all(k in at10 for k in (1, 2, 3)):
        holds = at10[1] > at10[2] > at10[3]
        status = REPRODUCED if holds else NOT_REPRODUCED
        cases = [{"series": None, "holds": holds,
                  "detail": ", ".join(f"series {k}: {at10[k] * 1e6:.0f} µN·m·rpm" for k in (1, 2, 3))}]
    else:
        status, cases = NOT_RUN, []
    out.append({"trend": "loop area at 10 min: series 1 > 2 > 3", "status": status, "cases": cases})

    # 3. torque rises with rest time at every speed of the up curve
    cases, ok = [], True
    for series, loops in sorted(by_series.items()):
        if len(loops) < 2:
            continue
        ups = [level_torques(l, "up") for l in loops]
        errs = [level_errors(l, "up") for l in loops]
        n = rising = compared = resolved = 0
        for a, b, ea, eb in zip(ups, ups[1:], errs, errs[1:]):
            for rpm in a:
                if rpm in b:
                    n += 1
                    rising += b[rpm] > a[rpm]
                    if rpm in ea and rpm in eb:
                        compared += 1
                        resolved += resolved_above(b[rpm], a[rpm], eb[rpm], ea[rpm])
        holds = n > 0 and rising == n
        ok &= holds
        cases.append({"series": series, "holds": holds,
                      "detail": f"{rising} of {n} (speed, consecutive test times) rise"
                                + resolution_note(resolved, compared)})
    out.append({"trend": "torque at a given speed rises with rest time (up curve)",
                "status": NOT_RUN if not cases else (REPRODUCED if ok else NOT_REPRODUCED), "cases": cases})

    # 4. up above down: every loop area positive
    cases, ok = [], True
    for series, loops in sorted(by_series.items()):
        for l in loops:
            up, down = level_torques(l, "up"), level_torques(l, "down")
            eu, ed = level_errors(l, "up"), level_errors(l, "down")
            pairs = [(up[r], down[r]) for r in down if r in up]
            above = sum(1 for a, b in pairs if a > b)
            with_errors = [r for r in down if r in up and r in eu and r in ed]
            above_resolved = sum(resolved_above(up[r], down[r], eu[r], ed[r]) for r in with_errors)
            holds = l["loop_area_Nm_rpm"] > 0
            ok &= holds
            cases.append({"series": series, "rest_min": l["rest_min"], "holds": holds,
                          "detail": f"A_u - A_d = {l['loop_area_grids']:.1f} grids; up above down at "
                                    f"{above} of {len(pairs)} speeds"
                                    + resolution_note(above_resolved, len(with_errors))})
    out.append({"trend": "up curve above down curve (A_u > A_d in every loop)",
                "status": NOT_RUN if not cases else (REPRODUCED if ok else NOT_REPRODUCED), "cases": cases})
    return out


def combine_readings(trends_by_reading):
    """{reading name: trends list} -> per trend: the readings that reproduce it, and the overall
    mark (reproduced under at least one reading)."""
    names = []
    for tl in trends_by_reading.values():
        for t in tl:
            if t["trend"] not in names:
                names.append(t["trend"])
    out = []
    for name in names:
        status = {r: next((t["status"] for t in tl if t["trend"] == name), NOT_RUN)
                  for r, tl in trends_by_reading.items()}
        yes = [r for r, s in status.items() if s == REPRODUCED]
        out.append({"trend": name, "by_reading": status, "reproduced_under": yes,
                    "overall": REPRODUCED if yes else (NOT_RUN if all(s == NOT_RUN for s in status.values())
                                                       else NOT_REPRODUCED)})
    return out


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


# ---- scene texts: the values and their sources -------------------------------------------------

_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-]+)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=\s*(.*)$")


def _split_comment(rest):
    """'value   # comment' -> (value text, comment text or ''), a '#' inside a string kept."""
    in_str, quote = False, ""
    for i, c in enumerate(rest):
        if in_str:
            if c == quote:
                in_str = False
        elif c in "\"'":
            in_str, quote = True, c
        elif c == "#":
            return rest[:i].strip(), rest[i + 1:].strip()
    return rest.strip(), ""


def _continues(block_text, comment):
    """Whether a key's comment continues the sentence of the comment block above it: the scenes
    wrap one sentence over a table header and its first keys ("...; assumed:" / "2e3 N/m as ...
    its effect" / "on the spread is measured ..."): the block ends in ':', ',' or ';', or in a
    word no sentence ends on (_OPEN_WORDS). A calibration's mark always starts its own."""
    if comment.startswith("calibrated by"):
        return False
    t = block_text.rstrip()
    words = t.split()
    return t.endswith((":", ",", ";")) or (bool(words) and words[-1] in _OPEN_WORDS)


# words a wrapped comment line of the scenes ends on mid-sentence ("which keeps the", "its effect")
_OPEN_WORDS = {"the", "a", "an", "of", "to", "and", "or", "its", "which", "with", "on", "in", "for", "by",
               "from", "effect", "as", "at", "that", "is", "are"}


def scene_parameters(text):
    """Every `key = value` of a scene with its source comment. A comment block is a comment and
    the comment-only lines under it (indented past column 0), joined with the comments of the
    next keys while they continue its sentence (_continues); every key of a block gets the
    block's text; a key without a comment takes its table header's block. Returns [{key, value,
    source, calibrated}], key dotted with its table ("contact.particle.friction")."""
    out = []
    table, header_block, block = "", None, None
    for line in text.splitlines():
        m = _HEADER.match(line)
        if m:
            table = m.group(1)
            hc = (m.group(2) or "").lstrip("#").strip()
            header_block = block = {"text": hc, "entries": [], "table": table} if hc else None
            continue
        if line.strip().startswith("#"):
            if block is not None and line[:1].isspace():
                block["text"] = (block["text"] + " " + line.strip().lstrip("#").strip()).strip()
            else:
                block = None
            continue
        m = _KEY.match(line)
        if not m:
            block = None
            continue
        value, comment = _split_comment(m.group(2))
        entry = {"key": f"{table}.{m.group(1)}" if table else m.group(1), "value": value, "source": "",
                 "calibrated": comment.startswith("calibrated by"), "_default": header_block}
        if comment:
            if block is not None and _continues(block["text"], comment):
                block["text"] += " " + comment
            else:
                block = {"text": comment, "entries": []}
            block["entries"].append(entry)
            entry["_block"] = block
        else:
            block = None
        out.append(entry)
    for e in out:
        b, d = e.pop("_block", None), e.pop("_default")
        if b is not None:
            e["source"] = b["text"]
        elif d is not None:
            e["source"] = f"[{d['table']}]: {d['text']}"
    return out


def merge_parameters(by_series):
    """{series: scene_parameters list} -> rows {key, values {series: value}, sources {series:
    source}} in the order of the first scene's keys."""
    keys = []
    for params in by_series.values():
        for p in params:
            if p["key"] not in keys:
                keys.append(p["key"])
    rows = []
    for k in keys:
        vals, srcs = {}, {}
        for series, params in by_series.items():
            for p in params:
                if p["key"] == k:
                    vals[series], srcs[series] = p["value"], p["source"]
        rows.append({"key": k, "values": vals, "sources": srcs})
    return rows


def fmt_pct(x):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100.0 * x:+.1f} %"
