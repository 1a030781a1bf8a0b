"""Each run's level torques and loop area against the first run's (the reference), from the
runs' summary.json (docs/COUPLING.md: its fields). Prints a Markdown table."""
import json
import os
import sys


def loop(run_dir):
    s = json.load(open(os.path.join(run_dir, "summary.json")))
    L = s["loops"][0]
    return s, L, {(l["direction"], l["rpm"]): l for l in L["levels"]}


def main(dirs):
    _, ref_loop, ref = loop(dirs[0])
    keys = list(ref)
    names = " | ".join(f"{d} {r:g}" for d, r in keys)
    print(f"| variant | wall (s) | loop area (grids) | torque error per level, % ({names}) | mean abs | max abs |")
    print("|---|---|---|---|---|---|")
    for d in dirs:
        s, L, lv = loop(d)
        err = [100.0 * (lv[k]["torque_Nm"] / ref[k]["torque_Nm"] - 1.0) for k in keys]
        mean_abs = sum(abs(e) for e in err) / len(err)
        print(f"| {os.path.basename(d)} | {s['wall_s']:.0f} | {L['loop_area_grids']:.1f} | "
              + " ".join(f"{e:+.1f}" for e in err) + f" | {mean_abs:.1f} | {max(abs(e) for e in err):.1f} |")
    print()
    print("reference torques (µN·m): " + ", ".join(f"{d} {r:g}: {ref[(d, r)]['torque_Nm'] * 1e6:.0f}" for d, r in keys))
    print("reference DEM windows (s): " + ", ".join(f"{ref[k]['dem_window_s']:.2f}" for k in keys))


if __name__ == "__main__":
    main(sys.argv[1:])
