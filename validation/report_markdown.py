"""The validation report's Markdown and figures: REPORT.md from the results of
validation/report.py's runs (report_analysis.py's rules), written atomically."""
import os

import report_analysis as ra
from report_analysis import SERIES
from report_runs import ROOT, toml_loads, fmt_s, toml_list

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
    w = [toml_loads(open(os.path.join(ROOT, cfg["visc_scene"][s]), encoding="utf-8").read())
         .get("protocol", {}).get("steady", {}).get("max_window_s", 4) for s in SERIES]
    return ", ".join(f"{x:g}" for x in dict.fromkeys(w))


def params_table(params):
    rows = []
    for p in params:
        vals = [p["values"].get(s, "–") for s in SERIES]
        srcs = list(dict.fromkeys(p["sources"].get(s, "") for s in SERIES))
        rows.append([f"`{p['key']}`"] + [f"`{v}`" for v in vals] + [" / ".join(x for x in srcs if x) or "–"])
    return md_table(["key", "series 1", "series 2", "series 3", "source"], rows)


def _head(a, cfg, runs, results, wall_s, started):
    """The title, the command, its run time, what ran and was reduced, the runs."""
    L = []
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

    return L


def _summary(a, runs, results):
    """The issue's two targets, decided from the sections below."""
    L = []
    ft_rows, ft_trends = results["flow_rows"], results["flow_trends"]
    visc, comb = results["visc"], results["combined"]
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
    # a calibrated.toml marks its lines "calibrated by thixodem calibrate"; the bundled scenes cite
    # the calibration file that gave their values (scenes/paper/calibrate-flowtable-series*.toml)
    calibrated = [p["key"] for p in results["flow_params"] if any(
        "calibrated by" in src or "calibrate-flowtable" in src for src in p["sources"].values())]
    L.append("- Flow-table scenes: " + (f"keys set by `thixodem calibrate`: {', '.join(f'`{k}`' for k in calibrated)}."
                                        if calibrated else "no key is marked as set by `thixodem calibrate`."))
    repro = [c for c in comb if c["overall"] == ra.REPRODUCED]
    L.append(f"- **The paper's viscometer trends reproduced under at least one reading**: {len(repro)} of {len(comb)}"
             + (": " + "; ".join(f"{c['trend']} ({', '.join(c['reproduced_under'])})" for c in repro) if repro else "")
             + f" (readings run in the DEM: {', '.join(visc) or 'none'}).")
    ftr = [t for t in ft_trends if t["status"] != ra.NOT_RUN]
    L.append(f"- Table 1's orderings reproduced by the simulated means: "
             f"{sum(1 for t in ftr if t['status'] == ra.REPRODUCED)} of {len(ftr)}.")
    L.append(f"- Eq 12 verification: {'pass' if results['eq12']['pass'] else 'FAIL'}.")

    return L


def _flow_table(results):
    """Section 1: Table 1 against the flow-table runs, the orderings, the parameters."""
    L = []
    ft_rows, ft_trends = results["flow_rows"], results["flow_trends"]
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

    return L


def _viscometer(results):
    """Section 2: the loops, the trends per reading, the kinetics-only readings."""
    L = []
    visc, trends, comb = results["visc"], results["trends"], results["combined"]
    L.append("\n## 2. Viscometer loops (Figs 7–10)\n")
    L.append("Torque per level (µN·m; the level's steady mean ± its samples' spread, then in "
             "parentheses ± its standard error where the window holds two batches of the run's "
             "`batch_angle_deg` (docs/COUPLING.md §4); `*` not steady "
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
                               + (f" (± {lv['torque_sem_Nm'] * 1e6:.0f})" if lv.get("torque_sem_Nm") is not None else "")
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
        L += [f"- {name}: {'holds' if ok else 'does not hold'}" for name, ok in ra.kinetics_indicator_checks(ind)]
        L.append("")
    L.append("### The paper's trends, over the readings run\n")
    L.append(md_table(["trend (paper §3.3, Fig. 10)"] + list(visc) + ["reproduced under"],
                      [[c["trend"]] + [c["by_reading"][r] for r in visc] +
                       [", ".join(c["reproduced_under"]) or "**none**"] for c in comb]))

    return L


def _kinetics(results):
    """Sections 3 and 4: the Eq 12 verification and the kinetics work-precision bench."""
    L = []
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

    return L


def _deviations(a, cfg, runs, results):
    """Section 5: the deviations found in the numbers, then the modelling causes."""
    L = []
    ft_rows, ft_trends = results["flow_rows"], results["flow_trends"]
    visc, comb = results["visc"], results["combined"]
    v, t = results["eq12"], results["bench"]["target"]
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
        "(docs/COUPLING.md §7, bench/RESULTS.md \"The converged reference\"). Over a whole loop, against 90° "
        "at every speed (series 1 after 10 min, density scale 100, one packing), the short windows read the "
        "level torques 2–240 % high and the loop area 9–15 × the reference's 93 grids. Against the protocol "
        "itself (every level turned whole at its own speed, `[protocol.steady] test = \"whole\"`) the scenes' "
        "defaults err by 78 % on average and the 0.3 s cap by 82 %; the converged loop is small (47 grids), "
        "made by the first two up levels, and flat at 4.45–4.80 mN·m elsewhere (bench/RESULTS.md "
        "\"whole levels\"): the areas and trends below are those of the transients after each speed change. "
        "A converged loop costs about 40 min of one core per test time at density scale 100 here; the "
        "`sem` test at 5 % about a third of that. Two whole-level runs of the same protocol and packing "
        "(another thread count: another trajectory) differ by 14 % per level and 4.6 × in loop area, so a "
        "converged loop is a mean over trajectories.",
        f"- **Wall stiffness.** The scenes' walls are k_n = {', '.join(kw)} N/m instead of Table 3's 2e6 N/m "
        "(whose critical step is about 1 µs); measured on one packing, 2e3 → 2e5 N/m moves the torque by "
        "0.5–5 %, inside the packing spread (§7).",
        "- **Packing noise.** Three packings (seeds) of the same viscometer scene give torques 15 % apart; the "
        "loops here are one packing's per series and reading, so differences between series of that order are "
        "not resolved.",
        "- **Bonds: too weak at Table 4's strengths, hardly ever broken at the flow table's.** At Table 4's "
        "a parallel bond of R̄ = 0.75 mm fails in shear after 23 nm of slip: 78–97 % of the bonds break in every "
        "macro step and are re-made, and the torque is the bed's contact friction (§7). With the calibrated "
        "factor (45–160 ×) almost none break in the viscometer (series 1 at 10 min, paper-table/refloc: 1.4 of "
        "about 16 700 per macro step): the kinetics' shear deflocculation removes bonds through the planner's "
        "targets, not through the rotor's stress.",
        "- **Torque scale.** The simulated torques are 10–50 × the paper's 50 µN·m grid: a frictional bed of "
        "3–6 mm spheres under gravity read by a 34.9 mm disc 25 mm deep (physics-audit §E); the grid counts are "
        "the paper's unit applied to these torques.",
        "- **The flow table's sample is the cone's volume.** With radii 1.5–3.0 mm the paper's 4378 particles "
        "hold 1.5 × the cone's volume of solid; the flow-table scenes take the cone's own volume, 2950 "
        "particles (docs/COUPLING.md §8.1), because Table 1 was measured on it. The viscometer keeps the "
        "paper's 5903.",
        "- **The radii reading.** Table 3's sizes are read as radii (physics-audit convention 5; §3.2 says "
        "diameters, which would give 29 cm³ of solid for a 261 cm³ cone); neither reading fits the paper's "
        "counts.",
        "- **The flow table runs in the `paper-table` reading.** In `si` (τ_B = 0.19 s) the kinetics "
        "flocculate a fresh sample within the first 0.1 s of the slump, so fresh and rested cones gave the "
        "same heap (194–226 mm whatever the inputs); in `paper-table` (τ_B = 2.7 min) a fresh sample stays "
        "dispersed through its test (docs/CALIBRATION.md §8). The viscometer scenes use the same reading.",
        "- **Rolling resistance is the project's, not the paper's.** Without it spheres on a flat frictional "
        "table roll without end; its value per mortar is calibrated on Table 1 right after mixing "
        "(docs/DEM.md \"Rolling resistance\", docs/CALIBRATION.md §8).",
        "- **The bonds are far stronger than Table 4's.** `[bonds] strength_scale` (a calibrated factor on "
        "σ_c and τ_c, tens to hundreds) makes the 10-min spreads: at Table 4's strengths a bond breaks after "
        "0.02–1 µm and every bond of a moving sample breaks in every macro step. The factor carries the "
        "brittle-bond idealisation (a bond broken for good until the next macro step re-makes it), not a "
        "floc's strength (docs/CALIBRATION.md §8).",
        "- **A rested sample holds or slumps.** Near Table 1's 10-min spread the bonded sample is at its "
        "yield under its own weight, and a packing decides whether the network holds (a heap some 55 mm "
        "high) or fails as a whole (a 26 mm layer): with four seeds one packing of series 1 and one of "
        "series 3 slumped to 208 and 260 mm while the others kept 130–140 and 185–202 mm. The mean over "
        "seeds then depends on how many slump; the brittle bonds make the threshold (docs/CALIBRATION.md §8).",
        "- **Unit readings.** `si` is audit convention 1; `paper-table` the paper's table units "
        "(docs/KINETICS.md): the trends are marked per reading, and a trend counts as reproduced when one "
        "reading reproduces it.",
    ]
    return L


def write_report(a, cfg, runs, results, report_dir, wall_s, started):
    """REPORT.md in report_dir, written under a temporary name and renamed; returns its path."""
    L = (_head(a, cfg, runs, results, wall_s, started) + _summary(a, runs, results) + _flow_table(results)
         + _viscometer(results) + _kinetics(results) + _deviations(a, cfg, runs, results))
    text = "\n".join(L) + "\n"
    out = os.path.join(report_dir, "REPORT.md")
    tmp = os.path.join(report_dir, f".REPORT.md.tmp.{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, out)
    return out


