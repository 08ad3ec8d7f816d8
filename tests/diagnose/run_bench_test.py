#!/usr/bin/env python3
"""bench/gap_bench/run_bench.py on fake diagnosis.json files: verdict matching, figures, --check.

No recoil run: each test writes DIR/caseNN/diagnosis.json (the docs/interface.md fields) and calls the
bench with --reuse DIR. Python 3 standard library only.
"""
import contextlib
import importlib.util
import io
import json
import os
import shutil
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
TSV = os.path.join(HERE, "gap_bench_cases.tsv")

spec = importlib.util.spec_from_file_location("run_bench", os.path.join(ROOT, "bench", "gap_bench", "run_bench.py"))
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)


def verdict(status, effect=None, alternatives=(), params=None, shrink=None):
    return {"status": status, "effect": effect, "alternatives": list(alternatives), "params": params or {},
            "heldout_shrink": shrink}


def right_answer(case):
    """The verdict a perfect diagnosis gives: the first accepted answer, parameters at the equivalent."""
    status, effect = case["accepted"][0]
    params = {}
    if case["equiv"] is not None:
        names, value = case["equiv"]
        params = {n: 1.0 for n in names}
        params[names[0]] = value
    if status in ("no_gap", "not_explained"):
        return verdict(status)
    return verdict(status, effect, params=params, shrink=0.9)


class GapBenchTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="gap_bench_test.")
        self.cases = {c["case"]: c for c in bench.read_cases(TSV)}

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def write(self, verdicts, data=None):
        for name, c in self.cases.items():
            v = verdicts.get(name, right_answer(c))
            os.makedirs(os.path.join(self.dir, name), exist_ok=True)
            path = os.path.join(self.dir, name, "diagnosis.json")
            with open(path, "w") as f:
                if isinstance(v, str):
                    f.write(v)
                else:
                    json.dump({"verdict": v, "candidates": [{"effect": v["effect"], "params": v["params"],
                                                            "heldout_shrink": v["heldout_shrink"], "delta_bic": -1.0}],
                               "timing": {"wall_time_s": 2.5}}, f)

    def run_bench(self, *extra):
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            rc = bench.main(["--reuse", self.dir, "--cases", TSV, "--json", "--check"] + list(extra))
        return rc, json.loads(out.getvalue())

    def by_case(self, result):
        return {r["case"]: r for r in result["cases"]}

    def first(self, family):
        return sorted(n for n, c in self.cases.items() if c["family"] == family)

    def test_the_expected_answers_pass_the_check_with_perfect_figures(self):
        self.write({})
        rc, r = self.run_bench()
        self.assertEqual(rc, 0, r["problems"])
        fam = r["figures"]["families"]
        self.assertEqual(fam["strong"]["top1_rate"], 1.0)
        self.assertEqual(fam["weak"]["top1_rate"], 1.0)
        self.assertEqual(fam["none"]["false_alarms"], 0)
        self.assertEqual(fam["outside"]["false_attributions"], 0)
        self.assertAlmostEqual(fam["strong"]["param_error_median"], 0.0)
        self.assertAlmostEqual(r["figures"]["overall"]["heldout_shrink_attributed_median"], 0.9)
        self.assertAlmostEqual(r["figures"]["overall"]["analysis_wall_time_s_median"], 2.5)

    def test_a_no_effect_case_with_a_gap_is_a_false_alarm(self):
        case = self.first("none")[0]
        self.write({case: verdict("partial", "rail_friction", shrink=0.3)})
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        self.assertEqual(r["figures"]["families"]["none"]["false_alarms"], 1)
        self.assertTrue(any(p.startswith(case) for p in r["problems"]), r["problems"])

    def test_an_attributed_out_of_library_case_is_a_false_attribution(self):
        case = self.first("outside")[0]
        self.write({case: verdict("attributed", "muscle_reaction", params={"M_0": 0.1}, shrink=0.8)})
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        self.assertEqual(r["figures"]["families"]["outside"]["false_attributions"], 1)

    def test_partial_and_not_explained_are_both_accepted_out_of_the_library(self):
        a, b = self.first("outside")[:2]
        self.write({a: verdict("partial", "hand_hardening", shrink=0.3), b: verdict("not_explained")})
        rc, r = self.run_bench()
        self.assertEqual(rc, 0, r["problems"])

    def test_an_ambiguous_pair_passes_when_it_names_the_truth_as_an_alternative(self):
        case = self.first("pair")[0]
        truth = self.cases[case]["effect"]
        other = "spring_preload" if truth != "spring_preload" else "rail_friction"
        self.write({case: verdict("ambiguous", other, alternatives=[truth], shrink=0.8)})
        rc, r = self.run_bench()
        self.assertEqual(rc, 0, r["problems"])
        self.assertTrue(self.by_case(r)[case]["pass"])
        self.assertFalse(self.by_case(r)[case]["top1"])
        self.assertTrue(self.by_case(r)[case]["named"])

    def test_an_ambiguous_pair_without_the_truth_fails(self):
        case = self.first("pair")[0]
        self.write({case: verdict("ambiguous", "return_bounce", alternatives=["muscle_reaction"], shrink=0.8)})
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)

    def test_weak_cases_may_miss_down_to_seventy_percent(self):
        weak = self.first("weak")
        self.assertEqual(len(weak), 8)
        miss = verdict("not_explained")
        self.write({w: miss for w in weak[:2]})
        rc, r = self.run_bench()
        self.assertEqual(rc, 0, r["problems"])
        self.assertAlmostEqual(r["figures"]["families"]["weak"]["top1_rate"], 0.75)
        self.write({w: miss for w in weak[:3]})
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        self.assertTrue(any(p.startswith("weak: top-1") for p in r["problems"]), r["problems"])

    def test_every_case_of_a_named_family_must_pass(self):
        case = self.first("weak")[0]
        self.write({case: verdict("not_explained")})
        rc, r = self.run_bench()
        self.assertEqual(rc, 0, "one weak miss is within the weak family's 70 %")
        rc, r = self.run_bench("--every-case-of", "weak")
        self.assertEqual(rc, 1)
        self.assertTrue(any(p.startswith(case) for p in r["problems"]), r["problems"])

    def test_the_gates_come_from_their_one_home_and_a_flag_overrides_them(self):
        weak = self.first("weak")
        self.write({w: verdict("not_explained") for w in weak[:4]})  # 4 of 8: 50 %, below the default 70 %
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        with open(bench.GATES_FILE) as f:
            gates = json.load(f)["benches"]["gap_bench"]
        self.assertLessEqual(gates["min_top1_weak"], 0.7)
        gates_path = os.path.join(self.dir, "gates.json")
        with open(gates_path, "w") as f:
            json.dump({"benches": {"lenient": {"min_top1_weak": 0.5, "why": "test"}}}, f)
        rc, r = self.run_bench("--gates-file", gates_path, "--gates", "lenient")
        self.assertEqual(rc, 0, r["problems"])
        rc, r = self.run_bench("--gates-file", gates_path, "--gates", "lenient", "--min-top1-weak", "0.6")
        self.assertEqual(rc, 1, "a flag given beside --gates overrides the file")
        with open(gates_path, "w") as f:
            json.dump({"benches": {"typo": {"min_top1_wek": 0.5}}}, f)
        with contextlib.redirect_stderr(io.StringIO()) as err:
            self.assertEqual(bench.main(["--reuse", self.dir, "--cases", TSV, "--gates-file", gates_path,
                                         "--gates", "typo"]), 2)
        self.assertIn("min_top1_wek", err.getvalue())
        with contextlib.redirect_stderr(io.StringIO()) as err:
            self.assertEqual(bench.main(["--reuse", self.dir, "--cases", TSV, "--gates", "no_such_bench"]), 2)
        self.assertIn("gap_bench_extended", err.getvalue())

    def test_one_missed_strong_case_fails_the_check(self):
        strong = self.first("strong")[0]
        self.write({strong: verdict("ambiguous", self.cases[strong]["effect"], alternatives=["rail_friction"],
                                    shrink=0.9)})
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        self.assertLess(r["figures"]["families"]["strong"]["top1_rate"], 0.9)

    def test_the_parameter_error_is_relative_to_the_equivalent_amplitude_or_product(self):
        cases = [n for n, c in self.cases.items() if c["equiv"] is not None and c["family"] == "strong"]
        product = next(n for n in cases if len(self.cases[n]["equiv"][0]) == 2)
        single = next(n for n in cases if len(self.cases[n]["equiv"][0]) == 1)
        names, value = self.cases[product]["equiv"]
        p = {names[0]: 2.0 * value, names[1]: 0.6}          # product 1.2 x the equivalent
        sn, sv = self.cases[single]["equiv"]
        self.write({product: verdict("attributed", self.cases[product]["effect"], params=p, shrink=0.9),
                    single: verdict("attributed", self.cases[single]["effect"], params={sn[0]: 0.5 * sv},
                                    shrink=0.9)})
        rc, r = self.run_bench()
        self.assertEqual(rc, 0, r["problems"])
        self.assertAlmostEqual(self.by_case(r)[product]["param_error"], 0.2)
        self.assertAlmostEqual(self.by_case(r)[single]["param_error"], 0.5)

    def test_a_parameter_error_gate_of_the_gates_file_fails_a_family_past_it(self):
        single = next(n for n, c in self.cases.items()
                      if c["equiv"] is not None and c["family"] == "strong" and len(c["equiv"][0]) == 1)
        sn, sv = self.cases[single]["equiv"]
        self.write({single: verdict("attributed", self.cases[single]["effect"], params={sn[0]: 1.3 * sv},
                                    shrink=0.9)})
        gates_path = os.path.join(self.dir, "gates.json")
        for cap, rc_expected in ((0.5, 0), (0.25, 1)):
            with open(gates_path, "w") as f:
                json.dump({"benches": {"b": {"max_param_error": {"strong": cap}}}}, f)
            rc, r = self.run_bench("--gates-file", gates_path, "--gates", "b")
            self.assertEqual(rc, rc_expected, r["problems"])
        self.assertTrue(any(p.startswith("strong: parameter error up to 30.0 %") and single in p
                            for p in r["problems"]), r["problems"])

    def test_a_low_held_out_shrink_where_attributed_fails_the_check(self):
        low = {}
        for n, c in self.cases.items():
            if c["family"] in ("weak", "strong", "pair"):
                v = right_answer(c)
                v["heldout_shrink"] = 0.55
                low[n] = v
        self.write(low)
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        self.assertTrue(any("held-out shrink" in p for p in r["problems"]), r["problems"])

    def test_an_unreadable_diagnosis_is_an_error_that_fails_the_check(self):
        case = self.first("strong")[0]
        self.write({case: "{not json"})
        rc, r = self.run_bench()
        self.assertEqual(rc, 1)
        self.assertEqual(self.by_case(r)[case]["status"], "error")

    def test_a_data_file_that_names_its_effect_breaks_blindness(self):
        self.write({})
        data = os.path.join(self.dir, "data")
        for n in self.cases:
            os.makedirs(os.path.join(data, n))
            for role in ("fit", "holdout"):
                with open(os.path.join(data, n, role + ".csv"), "w") as f:
                    f.write("# note: synthetic, seed 1\nt,s\n0,0\n")
        name = sorted(self.cases)[0]
        with open(os.path.join(data, name, "fit.csv"), "w") as f:
            f.write("# note: synthetic, feed_resistance\nt,s\n0,0\n")
        rc, r = self.run_bench("--data", data)
        self.assertEqual(rc, 1)
        self.assertTrue(any("names 'feed_resistance'" in p for p in r["problems"]), r["problems"])

    def test_the_committed_dataset_is_blind_and_complete(self):
        data = os.path.join(ROOT, "tests", "data", "gap_bench")
        self.assertEqual(bench.blindness_problems(data, list(self.cases.values())), [])
        for n in self.cases:
            for role in ("fit", "holdout"):
                self.assertTrue(os.path.isfile(os.path.join(data, n, role + ".csv")), (n, role))

    def test_a_bad_expected_answer_in_the_table_is_reported_with_its_line(self):
        bad = os.path.join(self.dir, "bad.tsv")
        with open(bad, "w") as f:
            f.write("case\tfamily\teffect\ttruth\tequivalent\texpected\n")
            f.write("case01\tweak\trail_friction\t-\tF_f=1\tattributed:rail_fiction\n")
        with self.assertRaisesRegex(bench.BenchError, r"bad.tsv:2: .*rail_fiction"):
            bench.read_cases(bad)


if __name__ == "__main__":
    unittest.main()
