"""``semiactive reproduce --quick`` end to end, and the claim verdicts computed from numbers.

Reference values and their sources
----------------------------------
* The paper's claimed improvements (10 %, 23 %, 6 %, 13 %, its text) are
  within a percentage point of its Tables 1 and 2: 1 - 3.0487/3.3885 =
  10.0 %, 1 - 4.3078/5.6376 = 23.6 %, 1 - 0.8319/0.8836 = 5.9 %,
  1 - 0.4841/0.5585 = 13.3 % (the text truncates 23.6 but rounds 5.9).
* Verdict rules (experiments.claims.evaluate_claims) are checked on
  hand-made metric tables whose verdicts follow from the rules by inspection.
* The end-to-end run uses the shipped quarter-car weights and a small 6-axle
  design (white road displacement, 12 v_def measurements: P has 33 states
  instead of 45) so that it finishes well inside the test budget; the
  controllers are cached in a temporary folder.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from experiments.baselines import CLASSICAL_FAMILY
from experiments.cli import main
from experiments.metrics import METRIC_UNITS
from experiments.claims import CLAIMS, PAPER_TABLES, evaluate_claims
from experiments.reproduce import (OPTIMAL_CONTROL_ENTRIES, TUNED_DESIGNS, shipped_tuned_designs, tuned_claim_sets,
                                  tuned_claims)
from experiments.claims import paper_improvement as _paper_improvement
from experiments.results import read_results

SMALL_SIX_AXLE = """\
# Small 6-axle design for the test suite only (33-state P): white road displacement at every wheel,
# CG heave through the absorbed-power filter, roll, force; measures v_def at every corner.
name: six_axle_small_test
plant: {kind: six_axle}
nominal_damping: 5000.0
disturbances:
  - input: x_r
    corners: all
    weight: {constant: 0.01}
performance:
  - output: a_heave
    weight: {absorbed_power: {gain: 1.0}}
  - output: a_roll
    weight: {constant: 0.5}
  - output: u
    corners: all
    weight: {constant: 1.0e-4}
measurements:
  - output: v_def
    corners: all
    noise: {constant: 1.0e-2}
structure: mirror
solver: {parallel: false}
"""


def test_claimed_improvements_are_the_papers_rounded_table_values():
    claimed = {c.key: c.claimed for c in CLAIMS if c.kind == "improvement"}
    assert claimed == {"qc_hinf_pdd_rms": 0.10, "qc_hinf_pdd_ap": 0.23, "sa_hinf_pdd_rms": 0.06,
                       "sa_hinf_pdd_ap": 0.13}
    for key, vehicle, metric in (("qc_hinf_pdd_rms", "quarter_car", "rms_accel"),
                                 ("qc_hinf_pdd_ap", "quarter_car", "absorbed_power_paper"),
                                 ("sa_hinf_pdd_rms", "six_axle", "rms_accel"),
                                 ("sa_hinf_pdd_ap", "six_axle", "absorbed_power_paper")):
        assert abs(_paper_improvement(vehicle, metric) - claimed[key]) < 0.01


def test_paper_tables_reproduce_every_paper_claim():
    # The paper's own numbers must satisfy every claim it makes (else a claim is mis-encoded).
    for vehicle, table in PAPER_TABLES.items():
        metrics = {label: {"rms_accel": rms, "absorbed_power_paper": ap, "switches_per_s": 0.0}
                   for label, (rms, ap) in table.items()}
        metrics["ADD"]["switches_per_s"] = 1.0  # the paper reports no chattering numbers, only the ranking
        verdicts = evaluate_claims(metrics, vehicle, "paper")
        assert {v.verdict for v in verdicts} == {"holds"}, [(v.claim.key, v.explanation) for v in verdicts]
        assert len(verdicts) == sum(1 for c in CLAIMS if c.vehicle == vehicle)


def test_verdict_rules():
    def table(hinf, pdd):
        return {"Hinf": {"rms_accel": hinf, "absorbed_power_paper": 1.0, "switches_per_s": 1.0},
                "PDD": {"rms_accel": pdd, "absorbed_power_paper": 2.0, "switches_per_s": 1.0},
                "ADD": {"rms_accel": 3.0, "absorbed_power_paper": 3.0, "switches_per_s": 2.0},
                "Passive": {"rms_accel": 4.0, "absorbed_power_paper": 4.0, "switches_per_s": 0.0}}

    def verdict(metrics, key):
        return next(v for v in evaluate_claims(metrics, "quarter_car", "r") if v.claim.key == key)

    assert verdict(table(0.904, 1.0), "qc_hinf_pdd_rms").verdict == "holds"       # 9.6 % rounds to 10 %
    assert verdict(table(0.94, 1.0), "qc_hinf_pdd_rms").verdict == "direction only"
    low = verdict(table(1.02, 1.0), "qc_hinf_pdd_rms")
    assert low.verdict == "does not hold" and low.measured == pytest.approx(-0.02)
    assert "2.0 % higher" in low.explanation and "claimed 10 % lower" in low.explanation
    assert verdict(table(1.0, 1.0), "qc_hinf_best_rms").verdict == "does not hold"  # a tie is not "best"
    assert verdict(table(0.5, 1.0), "qc_order_rms").verdict == "holds"
    assert verdict(table(1.5, 1.0), "qc_order_rms").verdict == "does not hold"


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("reproduce")
    design = root / "six_axle_small.yaml"
    design.write_text(SMALL_SIX_AXLE, encoding="utf-8")
    output = root / "out"
    status = main(["reproduce", "-o", str(output), "--quick", "--cache-dir", str(root / "cache"),
                   "--design", f"six_axle={design}", "--design", f"six_axle_vs={design}",
                   "--design", f"six_axle_tuned={design}", "--design", f"six_axle_tuned_direct={design}",
                   "--no-inertia-band", "-q"])
    assert status == 0
    return output, root


def test_quick_run_writes_every_file(quick_run):
    output, root = quick_run
    for name in ("report.md", "report.html", "results.json", "config.json"):
        assert (output / name).is_file(), name
    figures = sorted(p.name for p in (output / "figures").glob("*.png"))
    for vehicle, road in (("quarter_car", "paper_figure5"), ("six_axle", "paper_figure9")):
        for figure in ("road", "body_displacement", "body_acceleration", "absorbed_power", "damping"):
            assert f"{vehicle}__{road}__{figure}.png" in figures
    assert not list(output.parent.glob(".out.*"))  # the staging folder was renamed away
    # the controllers were cached by the weights hash: the two designs, the fair designs (issue 14)
    # and every shipped tuned design (issue 8); the 6-axle ones are all the small test file here
    from experiments.baselines import FAIR_DESIGNS
    from synthesis.design import shipped_design

    files = {shipped_design("quarter_car"), root / "six_axle_small.yaml"}
    files |= {shipped_design(name) for name in FAIR_DESIGNS["quarter_car"].values()}
    files |= {path for label, path in shipped_tuned_designs().items() if TUNED_DESIGNS[label][0] == "quarter_car"}
    assert len(list((root / "cache").glob("*.certificate.json"))) == len(files)


def test_results_json_has_every_metric_for_every_controller_and_vehicle(quick_run):
    output, _ = quick_run
    results = read_results(output)
    vehicles = {r.vehicle for r in results.runs}
    assert vehicles == {"quarter_car", "six_axle"}  # --no-inertia-band (the band runs are the same code)
    for vehicle in vehicles:
        roads = {r.road for r in results.runs if r.vehicle == vehicle}
        for road in roads:
            labels = {r.controller for r in results.select(vehicle=vehicle, road=road)}
            expected = {"Passive", "ADD", "PDD", "Hinf", "Hinf_direct"}
            expected |= {e.label for e in OPTIMAL_CONTROL_ENTRIES}  # issue 9: clipped LQ
            expected |= {e.label for e in CLASSICAL_FAMILY if e.runs_on(vehicle)}  # issue 14 baselines
            tuned = results.config["settings"]["tuned_designs"]  # the shipped ones and the fixture's --design
            expected |= {label for label in tuned if TUNED_DESIGNS[label][0] == vehicle}
            assert labels == expected, (vehicle, road)
    for run in results.runs:
        expected = set(METRIC_UNITS)
        if run.vehicle == "quarter_car":
            expected -= {"rms_pitch_accel", "rms_roll_accel"}
        assert set(run.metrics) == expected, (run.vehicle, run.road, run.controller)
    assert results.config["settings"]["quick"] is True
    assert "casadi" in results.versions and "semiactive" in results.versions


def test_report_gives_a_computed_verdict_for_every_claim(quick_run):
    output, _ = quick_run
    report = (output / "report.md").read_text(encoding="utf-8")
    results = read_results(output)
    for claim in CLAIMS:
        rows = [line for line in report.splitlines() if line.startswith(f"| {claim.key} |")]
        n_roads = len({r.road for r in results.runs if r.vehicle == claim.vehicle})
        road = "paper_figure5" if claim.vehicle == "quarter_car" else "paper_figure9"
        metrics = {r.controller: dict(r.metrics) for r in results.select(vehicle=claim.vehicle, road=road)}
        tuned = tuned_claim_sets(metrics, claim.vehicle, road)
        # the shipped H-inf, then each tuned design in its place (paper's scheme first)
        assert len(rows) == 1 + len(tuned), claim.key
        for row, checked in zip(rows, (evaluate_claims(metrics, claim.vehicle, road), *tuned.values())):
            verdicts = re.findall(r"\*\*(holds|direction only|does not hold)\*\*", row)
            assert len(verdicts) == n_roads, row  # the paper's stand-in road and the ISO roads
            # the verdict on the stand-in road follows from results.json
            assert verdicts[0] == next(v for v in checked if v.claim.key == claim.key).verdict
    # the bottom line counts the claims holding with each tuned design in H-inf's place, on the stand-in road
    from experiments.claims import CONTROLLER_DISPLAY

    bottom_line = report.split("\n## ", 1)[0]
    for vehicle, road in (("quarter_car", "paper_figure5"), ("six_axle", "paper_figure9")):
        metrics = {r.controller: dict(r.metrics) for r in results.select(vehicle=vehicle, road=road)}
        for label, verdicts in tuned_claim_sets(metrics, vehicle, road).items():
            holding = sum(v.verdict == "holds" for v in verdicts)
            assert f"{CONTROLLER_DISPLAY.get(label, label)} {holding} of {len(verdicts)}" in bottom_line, label
    assert "Table 1 analog" in report and "Table 2 analog" in report
    assert "Quick mode" in report
    assert "Tuning record (issue 5)" in report  # the shipped weights, with their tuning notes, are embedded
    assert "six_axle_small_test" in report      # ... and so is an overriding weights file


def test_html_report_is_self_contained(quick_run):
    output, _ = quick_run
    page = (output / "report.html").read_text(encoding="utf-8")
    images = re.findall(r'<img [^>]*src="([^"]+)"', page)
    assert images and all(src.startswith("data:image/png;base64,") for src in images)
    assert len(images) == sum(1 for line in (output / "report.md").read_text().splitlines()
                              if line.startswith("!["))
    assert "<link" not in page and "<script" not in page


def test_cached_controllers_are_reused(quick_run, tmp_path):
    _, root = quick_run
    from experiments.cache import ControllerCache

    cache = ControllerCache(root / "cache")
    entry = cache.get(root / "six_axle_small.yaml")
    assert entry.hit and entry.record.gamma is not None and entry.summary["certified"] is True
    disabled = ControllerCache(tmp_path / "unused", enabled=False)
    assert not disabled.get(Path(__file__).parent.parent / "synthesis" / "designs" / "quarter_car.yaml").hit
    assert not (tmp_path / "unused").exists()


def test_corrupt_cache_entry_is_a_miss(tmp_path):
    from experiments.cache import ControllerCache
    from synthesis.design import shipped_design

    cache = ControllerCache(tmp_path)
    first = cache.get(shipped_design("quarter_car"))
    assert not first.hit and first.entry.is_file()
    first.entry.write_text("{ not json", encoding="utf-8")
    again = cache.get(shipped_design("quarter_car"))
    assert not again.hit and again.problems  # reported, re-synthesized, rewritten
    assert cache.get(shipped_design("quarter_car")).hit


@pytest.mark.parametrize("argv,match", [
    (["--design", "truck=x.yaml"], "unknown design 'truck'"),
    (["--design", "six_axle=no/such.yaml"], "no such weights file"),
    (["--design", "six_axle"], "NAME=WEIGHTS.yaml"),
])
def test_bad_options_exit_2_and_write_nothing(argv, match, tmp_path, capsys):
    output = tmp_path / "out"
    assert main(["reproduce", "-o", str(output), "--quick", *argv]) == 2
    assert match in capsys.readouterr().err
    assert not output.exists()


def test_report_checks_the_claims_against_the_best_causal_law(quick_run):
    """Issue 14: the information table, the baselines' ratios and verdicts against the best causal law."""
    from experiments.baselines import evaluate_against_best_causal
    from experiments.claims import PAPER_CONTROLLERS

    output, _ = quick_run
    report = (output / "report.md").read_text(encoding="utf-8")
    results = read_results(output)
    assert "## What every controller measures" in report and "## The best causal law per road" in report
    for vehicle, road in (("quarter_car", "paper_figure5"), ("six_axle", "paper_figure9")):
        metrics = {r.controller: dict(r.metrics) for r in results.select(vehicle=vehicle, road=road)}
        classical = [e.label for e in CLASSICAL_FAMILY if e.classical and e.runs_on(vehicle)]
        expected = evaluate_against_best_causal(metrics, CLAIMS, vehicle, road,
                                                ["Passive", "ADD", "PDD", *classical], PAPER_CONTROLLERS)
        assert expected
        for verdict in expected:
            rows = [line for line in report.splitlines() if line.startswith(f"| {verdict.claim_key} (vs best causal) |")]
            assert len(rows) == 1, verdict.claim_key
            first = re.findall(r"\*\*(holds|direction only|does not hold)\*\*", rows[0])[0]
            assert first == verdict.verdict, rows[0]


def test_html_report_fits_the_window_in_chromium(quick_run, page_layout):
    # read as a person would: 1400 px wide (and a narrower laptop window), every figure loads, nothing
    # sticks out to the right (folded <details> are opened by the probe and measured too)
    output, _ = quick_run
    n_images = sum(1 for line in (output / "report.md").read_text().splitlines() if line.startswith("!["))
    for width in (1400, 1000):
        layout = page_layout(output / "report.html", width)
        assert layout["images"] == n_images and layout["broken"] == [], layout
        assert layout["scrollWidth"] <= layout["clientWidth"] and layout["wide"] == [], layout


def test_report_opens_with_the_bottom_line_and_the_headline_figures(quick_run):
    output, _ = quick_run
    page = (output / "report.html").read_text(encoding="utf-8")
    first_table = page.index("<table")
    assert page.index('class="callout"') < page.index('<img alt="Quarter car: metrics ÷ passive') < first_table
    assert page.index('<img alt="6-axle vehicle: metrics ÷ passive') < first_table
    markdown = (output / "report.md").read_text(encoding="utf-8")
    assert "![Quarter car: metrics ÷ passive per road" in markdown
    assert "figures/frequency__quarter_car.png" in markdown and "figures/frequency__six_axle.png" in markdown
    assert (output / "figures" / "headline__six_axle.png").is_file()


def test_tuned_claims_put_the_tuned_design_in_the_place_of_hinf():
    # hand-made numbers: the shipped H-inf loses to PDD on RMS, the tuned one wins by 12 %
    metrics = {"Passive": {"rms_accel": 5.0, "absorbed_power_paper": 10.0, "switches_per_s": 0.0},
               "ADD": {"rms_accel": 4.0, "absorbed_power_paper": 9.0, "switches_per_s": 300.0},
               "PDD": {"rms_accel": 3.0, "absorbed_power_paper": 6.0, "switches_per_s": 100.0},
               "Hinf": {"rms_accel": 3.2, "absorbed_power_paper": 6.5, "switches_per_s": 50.0},
               "Hinf_tuned": {"rms_accel": 2.64, "absorbed_power_paper": 5.9, "switches_per_s": 50.0}}
    shipped = {v.claim.key: v for v in evaluate_claims(metrics, "quarter_car", "r")}
    tuned = {v.claim.key: v for v in tuned_claims(metrics, "quarter_car", "r")}
    assert shipped["qc_hinf_pdd_rms"].verdict == "does not hold"
    assert tuned["qc_hinf_pdd_rms"].verdict == "holds" and tuned["qc_hinf_pdd_rms"].measured == pytest.approx(0.12)
    assert tuned["qc_hinf_pdd_ap"].verdict == "direction only"  # 1.7 % < the claimed 23 %
    assert tuned_claims({k: v for k, v in metrics.items() if k != "Hinf_tuned"}, "quarter_car", "r") == ()
    # every tuned design gets its own verdicts, the paper's scheme first: the direct-scheme one here wins by 20 %
    # on RMS (2.4 vs PDD's 3.0) and by 10 % on absorbed power (5.4 vs 6.0; the paper claims 23 %)
    metrics["Hinf_direct_tuned"] = {"rms_accel": 2.4, "absorbed_power_paper": 5.4, "switches_per_s": 50.0}
    sets = tuned_claim_sets(metrics, "quarter_car", "r")
    assert list(sets) == ["Hinf_tuned", "Hinf_direct_tuned"]
    assert {v.claim.key: v for v in sets["Hinf_tuned"]} == tuned
    direct = {v.claim.key: v for v in sets["Hinf_direct_tuned"]}
    assert direct["qc_hinf_pdd_rms"].verdict == "holds" and direct["qc_hinf_pdd_rms"].measured == pytest.approx(0.2)
    assert direct["qc_hinf_pdd_ap"].verdict == "direction only"
    assert tuned_claim_sets({k: v for k, v in metrics.items() if "tuned" not in k}, "quarter_car", "r") == {}


@pytest.mark.slow  # a 6-axle synthesis and five 90-state certificates (~40 s here)
def test_inertia_band_robustness_of_the_six_axle_k(tmp_path):
    from experiments.cache import ControllerCache
    from experiments.reproduce import inertia_band_robustness
    from synthesis.design import shipped_design

    record = ControllerCache(tmp_path, enabled=True).get(shipped_design("six_axle")).record
    out = inertia_band_robustness(shipped_design("six_axle"), record)
    assert set(out["members"]) == {"nominal", "low end", "high end", "low pitch, high roll", "high pitch, low roll"}
    # reference: the nominal member is the design's own loop, certified by the synthesis
    assert out["nominal_norm"] == pytest.approx(record.certified_norm, rel=1e-6)
    assert out["worst_norm"] >= out["nominal_norm"] * (1 - 1e-9) and out["all_stable"]
