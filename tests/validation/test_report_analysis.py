#!/usr/bin/python3
"""The validation report's rules (validation/report_analysis.py, and the scene edits and cost
model of validation/report_runs.py) on synthetic summaries, against values worked out by hand."""
import math
import os
import sys
import unittest

SRC = os.environ.get("THIXODEM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(SRC, "validation"))
import report_runs as rr  # noqa: E402
import report_analysis as ra  # noqa: E402


def ft_summary(series, tests):
    return {"test": "flow-table", "series": series,
            "tests": [{"rest_min": r, "spread_diameter_mm": d, "came_to_rest": True, "strays": 0} for r, d in tests]}


def loop(rest, area, up, down):
    """A loop of the rpm -> torque maps up and down (N m); area in N m rpm (grids = area / 25e-6)."""
    lv = [{"rpm": r, "direction": "up", "torque_Nm": t, "torque_std_Nm": 0.0, "steady": True} for r, t in up.items()]
    lv += [{"rpm": r, "direction": "down", "torque_Nm": t, "torque_std_Nm": 0.0, "steady": True} for r, t in down.items()]
    return {"rest_min": rest, "levels": lv, "loop_area_Nm_rpm": area, "loop_area_grids": area / 25e-6}


class FlowTable(unittest.TestCase):
    def test_relative_error_is_the_papers(self):
        self.assertAlmostEqual(ra.relative_error(220.0, 200.0), 0.10)
        self.assertAlmostEqual(ra.relative_error(135.0, 150.0), -0.10)
        with self.assertRaises(ValueError):
            ra.relative_error(1.0, 0.0)

    def test_rows_against_table1(self):
        runs = [(1, ft_summary(1, [(0, 200.0), (10, 140.0)])), (2, ft_summary(1, [(0, 210.0), (10, 142.0)])),
                (3, ft_summary(1, [(0, 220.0)])), (1, ft_summary(2, [(0, 300.0)]))]
        rows = {(r["series"], r["rest_min"]): r for r in ra.flow_table_rows(runs)}
        r = rows[(1, 0.0)]  # 200, 210, 220 against 210: mean 210, sample sd 10
        self.assertEqual(r["seeds"], [1, 2, 3])
        self.assertAlmostEqual(r["mean_mm"], 210.0)
        self.assertAlmostEqual(r["sd_mm"], 10.0)
        self.assertAlmostEqual(r["rel_error_mean"], 0.0)
        self.assertAlmostEqual(r["rel_errors"][0], -10.0 / 210.0)
        self.assertTrue(r["within_target"] and r["all_seeds_within_target"])  # 4.76 % each
        self.assertAlmostEqual(r["noise_rel"], 10.0 / 210.0)
        self.assertFalse(r["target_resolved"])  # 5 % < 2 x 4.76 %
        r = rows[(1, 10.0)]  # 140, 142 against 135: mean 141, +4.44 %, sd sqrt(2)
        self.assertAlmostEqual(r["rel_error_mean"], 6.0 / 135.0)
        self.assertTrue(r["within_target"])
        self.assertFalse(r["all_seeds_within_target"])  # 142 is +5.19 %
        self.assertAlmostEqual(r["sd_mm"], math.sqrt(2.0))
        self.assertTrue(r["target_resolved"])
        r = rows[(2, 0.0)]  # one seed: 300 against 253
        self.assertAlmostEqual(r["rel_error_mean"], 47.0 / 253.0)
        self.assertFalse(r["within_target"])
        self.assertIsNone(r["sd_mm"])
        self.assertIsNone(r["target_resolved"])

    def test_table1_orderings(self):
        runs = [(1, ft_summary(1, [(0, 210.0), (10, 141.0)])), (1, ft_summary(2, [(0, 250.0)])),
                (1, ft_summary(3, [(0, 240.0), (10, 250.0)]))]
        t = {x["trend"]: x["status"] for x in ra.flow_table_trends(ra.flow_table_rows(runs))}
        self.assertEqual(t["series 1: the spread after 10 min is smaller than right after mixing"], ra.REPRODUCED)
        self.assertEqual(t["series 2: the spread after 10 min is smaller than right after mixing"], ra.NOT_RUN)
        self.assertEqual(t["series 3: the spread after 10 min is smaller than right after mixing"], ra.NOT_REPRODUCED)
        self.assertEqual(t["rest 0 min: spread of series 1 < 2 < 3"], ra.NOT_REPRODUCED)  # 210 < 250 > 240
        self.assertEqual(t["rest 10 min: spread of series 1 < 2 < 3"], ra.NOT_RUN)


class Viscometer(unittest.TestCase):
    def summaries(self):
        s1 = {"series": 1, "loops": [loop(0, 1e-4, {5: 1.0, 10: 2.0}, {5: 0.5}),
                                     loop(5, 2e-4, {5: 1.5, 10: 2.5}, {5: 0.6}),
                                     loop(10, 3e-4, {5: 2.0, 10: 3.0}, {5: 0.7})]}
        s2 = {"series": 2, "loops": [loop(10, 1e-4, {5: 1.2, 10: 2.2}, {5: 1.3}),  # listed out of order
                                     loop(0, 2e-4, {5: 1.1, 10: 2.1}, {5: 1.0})]}
        s3 = {"series": 3, "loops": [loop(0, 0.5e-4, {5: 1.0, 10: 2.0}, {5: 0.9}),
                                     loop(10, 0.6e-4, {5: 1.1, 10: 1.9}, {5: 1.0})]}
        return [s1, s2, s3]

    def test_the_four_trends(self):
        t = {x["trend"]: x for x in ra.viscometer_trends(self.summaries())}
        grows = t["loop area grows with rest time (each series)"]
        self.assertEqual(grows["status"], ra.NOT_REPRODUCED)  # series 2: 2e-4 at 0 min, 1e-4 at 10
        self.assertEqual([c["holds"] for c in grows["cases"]], [True, False, True])
        order = t["loop area at 10 min: series 1 > 2 > 3"]
        self.assertEqual(order["status"], ra.REPRODUCED)  # 3e-4 > 1e-4 > 0.6e-4
        rises = t["torque at a given speed rises with rest time (up curve)"]
        self.assertEqual(rises["status"], ra.NOT_REPRODUCED)  # series 3 at 10 rpm: 2.0 -> 1.9
        self.assertEqual([c["holds"] for c in rises["cases"]], [True, True, False])
        self.assertIn("1 of 2", rises["cases"][2]["detail"])
        self.assertIn("4 of 4", rises["cases"][0]["detail"])
        above = t["up curve above down curve (A_u > A_d in every loop)"]
        self.assertEqual(above["status"], ra.REPRODUCED)  # every area > 0
        # series 2 at 10 min: the area is positive but the 5 rpm down torque (1.3) is above the up (1.2)
        s2_10 = [c for c in above["cases"] if c["series"] == 2 and c["rest_min"] == 10][0]
        self.assertIn("0 of 1 speeds", s2_10["detail"])

    def test_trends_count_what_the_error_bars_resolve(self):
        # up 2.0 ± 0.3 against down 0.9 ± 0.4 at 5 rpm: 1.1 > 2 × 0.5, resolved; at 10 min the
        # 5 rpm up torque rises 2.0 -> 2.5, but by less than 2 × hypot(0.3, 0.3) = 0.85
        s = [{"series": 1, "loops": [loop(0, 1e-4, {5: 2.0, 10: 3.0}, {5: 0.9}),
                                     loop(10, 2e-4, {5: 2.5, 10: 3.1}, {5: 2.4})]}]
        for lv in s[0]["loops"][0]["levels"] + s[0]["loops"][1]["levels"]:
            lv["torque_sem_Nm"] = {(5, "up"): 0.3, (5, "down"): 0.4}.get((lv["rpm"], lv["direction"]))
        t = {x["trend"]: x for x in ra.viscometer_trends(s)}
        above = t["up curve above down curve (A_u > A_d in every loop)"]["cases"]
        self.assertIn("up above down at 1 of 1 speeds; 1 of 1 by more than 2 standard errors", above[0]["detail"])
        self.assertIn("up above down at 1 of 1 speeds; 0 of 1 by more than 2 standard errors", above[1]["detail"])
        rises = t["torque at a given speed rises with rest time (up curve)"]["cases"][0]
        self.assertIn("2 of 2 (speed, consecutive test times) rise; 0 of 1 by more than 2 standard errors",
                      rises["detail"])
        # without error bars (older summaries, short windows) nothing is added
        plain = {x["trend"]: x for x in ra.viscometer_trends(self.summaries())}
        self.assertNotIn("standard errors", plain["up curve above down curve (A_u > A_d in every loop)"]["cases"][0]["detail"])

    def test_a_negative_loop_and_missing_cases(self):
        s = self.summaries()
        s[0]["loops"][1]["loop_area_Nm_rpm"] = -1e-5
        t = {x["trend"]: x["status"] for x in ra.viscometer_trends(s)}
        self.assertEqual(t["up curve above down curve (A_u > A_d in every loop)"], ra.NOT_REPRODUCED)
        one = [{"series": 1, "loops": [loop(0, 1e-4, {5: 1.0}, {})]}]
        t = {x["trend"]: x["status"] for x in ra.viscometer_trends(one)}
        self.assertEqual(t["loop area grows with rest time (each series)"], ra.NOT_RUN)
        self.assertEqual(t["loop area at 10 min: series 1 > 2 > 3"], ra.NOT_RUN)
        self.assertEqual(t["torque at a given speed rises with rest time (up curve)"], ra.NOT_RUN)

    def test_reproduced_under_at_least_one_reading(self):
        a = [{"trend": "x", "status": ra.REPRODUCED}, {"trend": "y", "status": ra.NOT_REPRODUCED}]
        b = [{"trend": "x", "status": ra.NOT_REPRODUCED}, {"trend": "y", "status": ra.NOT_REPRODUCED}]
        c = {x["trend"]: x for x in ra.combine_readings({"si/refloc": a, "paper-table/refloc": b})}
        self.assertEqual(c["x"]["reproduced_under"], ["si/refloc"])
        self.assertEqual(c["x"]["overall"], ra.REPRODUCED)
        self.assertEqual(c["y"]["reproduced_under"], [])
        self.assertEqual(c["y"]["overall"], ra.NOT_REPRODUCED)


class KineticsOnly(unittest.TestCase):
    def test_indicator_checks(self):
        def row(series, t0, k_nt, after, still):
            return {"series": series, "t0_min": t0, "k_nt": k_nt, "x_f_after": after, "x_f_still": still}
        rows = [row(1, 0, 100, 0.5, 0.6), row(1, 10, 300, 0.7, 0.8), row(2, 0, 90, 0.5, 0.6),
                row(2, 10, 200, 0.7, 0.8), row(3, 0, 50, 0.5, 0.6), row(3, 10, 100, 0.7, 0.8)]
        self.assertEqual([ok for _, ok in ra.kinetics_indicator_checks({"rows": rows})], [True, True, True])
        rows[3]["k_nt"] = 400  # series 2 above series 1 at 10 min
        rows[5]["x_f_after"] = 0.85  # the shear left more structure than the rest would
        self.assertEqual([ok for _, ok in ra.kinetics_indicator_checks({"rows": rows})], [True, False, False])
        rows[1]["k_nt"] = 50  # series 1 falls with rest
        self.assertFalse(ra.kinetics_indicator_checks({"rows": rows})[0][1])


SCENE = """# head comment
test = "flow-table"
name = "a # not a comment"   # the run's name
seed = 1
[contact.particle]          # Table 3 (N/m)
k_n_N_per_m = 1200
friction = 0.3              # calibrated by thixodem calibrate 2026-12-21 (c.toml): was 0.2; Table 3
                            # second line of its comment
# a free comment
C_n = 0.3
[dem]
density_scale = 1           # no inertia scaling
[contact.wall]              # Table 3 gives 2e6 N/m; assumed:
k_n_N_per_m = 2e3           # 2e3 N/m, which keeps the
k_s_N_per_m = 2e3           # wall overlaps small
friction = 0.4              # Table 3
"""


class Scenes(unittest.TestCase):
    def test_parameters_and_sources(self):
        p = {x["key"]: x for x in ra.scene_parameters(SCENE)}
        self.assertEqual(p["name"]["value"], '"a # not a comment"')
        self.assertEqual(p["name"]["source"], "the run's name")
        self.assertEqual(p["seed"]["source"], "")
        self.assertEqual(p["contact.particle.k_n_N_per_m"]["source"], "[contact.particle]: Table 3 (N/m)")
        f = p["contact.particle.friction"]
        self.assertEqual(f["value"], "0.3")
        self.assertTrue(f["calibrated"])
        self.assertTrue(f["source"].endswith("Table 3 second line of its comment"))
        self.assertEqual(p["contact.particle.C_n"]["source"], "[contact.particle]: Table 3 (N/m)")
        self.assertEqual(p["dem.density_scale"]["source"], "no inertia scaling")
        # one sentence wrapped over a header and two keys is the source of both keys
        whole = "Table 3 gives 2e6 N/m; assumed: 2e3 N/m, which keeps the wall overlaps small"
        self.assertEqual(p["contact.wall.k_n_N_per_m"]["source"], whole)
        self.assertEqual(p["contact.wall.k_s_N_per_m"]["source"], whole)
        self.assertEqual(p["contact.wall.friction"]["source"], "Table 3")
        m = ra.merge_parameters({1: ra.scene_parameters(SCENE), 2: ra.scene_parameters(SCENE.replace("1200", "900"))})
        row = [r for r in m if r["key"] == "contact.particle.k_n_N_per_m"][0]
        self.assertEqual(row["values"], {1: "1200", 2: "900"})

    def test_set_scene_value(self):
        t = rr.set_scene_value(SCENE, "", "seed", "7", "repeat")
        self.assertIn("seed = 7   # validation/report.py: repeat (the scene: 1)", t)
        t = rr.set_scene_value(SCENE, "", "threads", "1", "x")  # a root key: before the first table
        self.assertEqual(rr.toml_loads(t)["threads"], 1)
        self.assertLess(t.index("threads = 1"), t.index("[contact.particle]"))
        t = rr.set_scene_value(SCENE, "dem", "dt_safety", "0.1", "x")  # a new key in a table
        self.assertEqual(rr.toml_loads(t)["dem"]["dt_safety"], 0.1)
        t = rr.set_scene_value(SCENE, "protocol.steady", "max_window_s", "0.3", "x")  # a new table
        self.assertEqual(rr.toml_loads(t)["protocol"]["steady"]["max_window_s"], 0.3)
        t = rr.set_scene_value(SCENE, "contact.particle", "friction", "0.5", "x")
        self.assertEqual(rr.toml_loads(t)["contact"]["particle"]["friction"], 0.5)

    def test_cost_model(self):
        # 1000 particles, S = 1, walls 2e3 N/m: dt 1.6e-5 s; settling 0.8 s; one level at 10 rpm:
        # 1.3 x 15 deg / 60 deg/s = 0.325 s, two test times: 0.65 s; 1.45 s / 1.6e-5 x 1000 / 3.5e6
        sc = {"test": "viscometer", "sample": {"particles": 1000}, "contact": {"wall": {"k_n_N_per_m": 2e3}},
              "protocol": {"rpm": [10]}, "rest_min": [0, 10]}
        self.assertAlmostEqual(rr.estimate_core_s(sc), 1.45 / 1.6e-5 * 1000 / 3.5e6)


if __name__ == "__main__":
    unittest.main(verbosity=2)
