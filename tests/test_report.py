"""The shared report builder (experiments.report), the report figures, and the page in a real browser.

Reference values and their sources
----------------------------------
* Ratios in :func:`ratio_table` are plain divisions of the given numbers
  (0.5 / 1.0 = 0.500×, 3 / 2 = 1.500×), checked by hand.
* :func:`in_phase_response` is compared with python-control's
  ``frequency_response`` of the same model with its inputs summed (an
  independent implementation).
* :func:`weight_bound` with constant weights is ``gamma * sqrt(m) / |W_z|``
  for ``m`` wheels with unit disturbance weights (the formula in its
  docstring, evaluated by hand); the certificate's bound must lie above
  the K-P_m loop's response on the shipped quarter-car design (the certified
  norm bounds every channel: a theorem, checked numerically).
* :func:`equivalent_damping` of a linear damper ``F = c v`` is ``c`` exactly.
"""

from __future__ import annotations

import math
import re
from types import SimpleNamespace

import control
import numpy as np
import pytest

from experiments.report import (Cell, Report, Table, VerdictItem, ratio_table, split_table, verdict_cell,
                                verdict_tone)
from experiments.report_figures import (FrequencyCurve, frequency_figure, headline_figure, in_phase_response,
                                        weight_bound)

METRICS = {"road A": {"Passive": {"rms_accel": 1.0, "wk_rms": 2.0},
                      "PDD": {"rms_accel": 0.8, "wk_rms": 3.0},
                      "Bound": {"rms_accel": 0.5}},
           "road B": {"Passive": {"rms_accel": 2.0, "wk_rms": 1.0},
                      "PDD": {"rms_accel": 3.0, "wk_rms": 1.0}}}


def _figure():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4, 3), dpi=50)
    FigureCanvasAgg(figure)
    figure.add_subplot().plot([0, 1], [1, 0])
    return figure


def _sample_report() -> Report:
    report = Report("A test report", intro="made by `tests/test_report.py`")
    report.callout("Bottom line", ["**PDD** wins on road A", VerdictItem("holds", "claim one")])
    top = report.section("Figures first")
    top.figure(_figure(), "line", "a line")
    top.add(ratio_table(METRICS, ("rms_accel", "wk_rms"), ("Passive", "PDD")))
    top.verdicts([("holds", "claim one"), ("direction only", "claim two"), ("does not hold", "claim three"),
                  VerdictItem("3 of 4", "custom word with a tone", tone="mixed")])
    folded = report.details("Long tables")
    folded.table(tuple(f"column_{i} with a long header" for i in range(10)),
                 [tuple(f"{1234.5678 * i * j:.6g}" for j in range(10)) for i in range(6)], caption="wide")
    folded.code("x" * 500)  # one long unbreakable line
    sub = report.section("Another").section("Nested")
    sub.paragraph("https://example.org/" + "a" * 300)
    return report


def test_ratio_table_divides_marks_and_bolds_the_best():
    table = ratio_table(METRICS, ("rms_accel", "wk_rms"), ("Passive", "PDD"), names={"PDD": "P.D.D."})
    assert table.header[0] == "controller" and len(table.header) == 1 + 2 * 2 * 2
    assert table.groups[1] == ("road A: rms_accel", 2) and sum(s for _, s in table.groups) == len(table.header)
    rows = {row[0]: row[1:] for row in table.rows}
    assert set(rows) == {"Passive", "P.D.D.", "Bound"}
    bound = rows["Bound"]
    assert bound[0].text == "0.500×" and bound[0].tone == "good" and bound[0].strong  # 0.5 / 1.0, the best
    assert bound[1].text == "0.625×"                                                   # 0.5 / 0.8
    assert bound[2].text == "-" and bound[2].tone is None                              # no wk_rms
    assert rows["P.D.D."][2].text == "1.500×" and rows["P.D.D."][2].tone == "bad"      # 3 / 2
    assert rows["Passive"][0].tone == "neutral"                                        # itself
    assert rows["P.D.D."][6].text == "1.000×" and rows["P.D.D."][6].tone == "neutral"  # road B wk: 1 / 1
    with pytest.raises(ValueError, match="references"):
        ratio_table(METRICS, ("rms_accel",), ())


def test_verdicts_carry_a_symbol_and_a_colour_class():
    assert verdict_tone("holds") == "good" and verdict_tone("Direction only") == "mixed"
    assert verdict_tone("does not hold") == "bad" and verdict_tone("maybe") is None
    files = _sample_report().files()
    markdown = files["report.md"].decode()
    page = files["report.html"].decode()
    assert "- ✔ **holds**: claim one" in markdown and "- ◐ **direction only**: claim two" in markdown
    assert "- ✘ **does not hold**: claim three" in markdown
    for tone, symbol in (("good", "✔"), ("mixed", "◐"), ("bad", "✘")):
        assert re.search(rf'class="tone-{tone}"><span class="sym"[^>]*>{symbol}</span>', page), tone
    cell = verdict_cell("holds", "numbers")
    assert cell.tone == "good" and cell.note == "numbers"
    with pytest.raises(ValueError, match="tone"):
        Cell("x", tone="green")


def test_inline_markup_in_html_follows_markdown():
    """``code``, **bold** and *italic* become HTML as Markdown renders them; a product such as
    ``2 * 3 * 4`` or ``a*b*c`` stays text (the bound section's *achievable* showed its asterisks)."""
    from experiments.report import _inline_html

    assert _inline_html("an *achievable* value, **bold**, `x`") == \
        "an <em>achievable</em> value, <strong>bold</strong>, <code>x</code>"
    assert _inline_html("*Fraction of achievable* = (p - l)") == "<em>Fraction of achievable</em> = (p - l)"
    for text in ("2 * 3 * 4", "a*b*c", "0.05 / (s + 0.6) * w"):
        assert _inline_html(text) == text


def test_html_is_one_self_contained_file_and_markdown_references_the_figures():
    files = _sample_report().files()
    assert set(files) == {"report.md", "report.html", "figures/line.png"}
    page = files["report.html"].decode()
    assert '<img alt="a line" src="data:image/png;base64,' in page
    assert "<script" not in page and "<link" not in page and "http" not in page.split("</style>")[0]
    assert page.count("<details>") == 1 and "<summary>Long tables</summary>" in page
    assert '<section id="figures-first">' in page and '<section id="nested">' in page
    markdown = files["report.md"].decode()
    assert "![a line](figures/line.png)" in markdown
    assert "## Figures first" in markdown and "### Nested" in markdown
    assert "<details>" in markdown and "| road A: rms_accel ÷ Passive |" in markdown


def test_split_table_repeats_the_first_column():
    table = Table(("controller", "a", "b", "c", "d", "e"), (("x", 1, 2, 3, 4, 5), ("y", 6, 7, 8, 9, 10)), "cap")
    parts = split_table(table, max_columns=3)
    assert [p.header for p in parts] == [("controller", "a", "b"), ("controller", "c", "d"), ("controller", "e")]
    assert parts[1].rows == (("x", 3, 4), ("y", 8, 9)) and parts[0].caption == "cap" and parts[1].caption == ""
    assert split_table(table, max_columns=6) == (table,)
    with pytest.raises(ValueError, match="max_columns"):
        split_table(table, max_columns=1)


def test_builder_rejects_bad_blocks_and_names():
    report = Report("x")
    with pytest.raises(ValueError, match="figure name"):
        report.figure(_figure(), "../escape", "no")
    with pytest.raises(ValueError, match="report block"):
        report.add("a bare string")
    with pytest.raises(ValueError, match="row 0 has 1 cells"):
        Table(("a", "b"), (("only one",),))
    report.image("figures/a.png", "a", b"one")
    with pytest.raises(ValueError, match="added twice"):
        report.image("figures/a.png", "a", b"two")
    report.image("figures/b.png", "missing bytes")
    with pytest.raises(ValueError, match="was not rendered"):
        report.files()


def test_in_phase_response_matches_python_control():
    car = __import__("plants").QuarterCar.paper()
    model = car.linear_model(5000.0)
    inputs, outputs = list(model.input_labels), list(model.output_labels)
    row, col = outputs.index("a_s"), inputs.index("x_r")
    f = np.array([0.3, 1.2, 5.0, 11.0])
    ours = in_phase_response(model.A, np.asarray(model.B)[:, [col]], np.asarray(model.C)[row],
                             np.asarray(model.D)[row, [col]], f)
    siso = control.ss(model.A, np.asarray(model.B)[:, [col]], np.asarray(model.C)[[row]],
                      np.asarray(model.D)[[row]][:, [col]])
    theirs = control.frequency_response(siso, 2 * np.pi * f)
    np.testing.assert_allclose(ours, np.asarray(theirs.complex).reshape(-1), rtol=1e-10)


def test_weight_bound_with_constant_weights_is_gamma_sqrt_m_over_wz():
    f = np.array([1.0, 10.0])
    one, two = control.tf([1.0], [1.0]), control.tf([2.0], [1.0])
    bound = weight_bound(0.5, [two], [[one]] * 4, f)
    np.testing.assert_allclose(bound, 0.5 * math.sqrt(4) / 2.0)
    # two weights into one wheel add in power; two performance weights too
    bound = weight_bound(1.0, [one, one], [[one, one]], f)
    np.testing.assert_allclose(bound, math.sqrt(1 / 2) / math.sqrt(2))


def test_equivalent_damping_of_a_linear_damper_is_its_coefficient():
    from experiments.reproduce_report import equivalent_damping

    car = __import__("plants").QuarterCar.paper()
    v = np.sin(np.linspace(0, 20, 400))
    result = SimpleNamespace(case=SimpleNamespace(plant=car), force=(3210.0 * v)[:, None], outputs={"v_def": v})
    np.testing.assert_allclose(equivalent_damping(result), [3210.0])


def test_hinf_loop_stays_under_its_weights_bound():
    # The certificate ||W_z T W_w||_inf <= gamma bounds the road -> a_s channel of the K-P_m loop.
    from controllers.hinf import HinfModelFollowing, resolve_record
    from experiments.reproduce_report import frequency_curves
    from plants import QuarterCar, SemiActiveDamper

    car, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    record = resolve_record(design="quarter_car")
    scenario = SimpleNamespace(plant=car)
    curves = frequency_curves(scenario, {"Hinf": HinfModelFollowing(car, damper, record)}, [None], {}, damper)
    kinds = [c.kind for c in curves]
    assert kinds == ["response", "response", "bound", "context", "context"]
    response, bound = curves[1].magnitude, curves[2].magnitude
    assert np.all(response <= bound * (1 + 1e-6)), float(np.max(response / bound))
    assert np.max(response / bound) > 0.5  # and the bound is not vacuous: the loop comes close to it somewhere


def test_report_figures_draw_arbitrary_controllers():
    data = {road: {**table, **{f"law {i}": {"rms_accel": 0.9 + 0.01 * i} for i in range(7)}}
            for road, table in METRICS.items()}
    figure = headline_figure(data, ("rms_accel", "wk_rms", "not_a_metric"), reference="Passive",
                             paper={"road A": {"PDD": {"rms_accel": 0.61}}})
    assert len(figure.axes) == 3  # two roads and the colour bar
    texts = [t.get_text() for t in figure.axes[0].texts]
    assert "0.80" in texts and "paper 0.61" in texts and "0.50" in texts
    with pytest.raises(ValueError, match="reference"):
        headline_figure(data, ("rms_accel",), reference="Nobody")
    f = np.logspace(-1, 1, 5)
    curves = [FrequencyCurve("a", f, f), FrequencyCurve("a bound", f, 2 * f, kind="bound")]
    assert frequency_figure(curves, ylabel="|T|", bands=((4, 8, "4-8 Hz"),)).axes
    with pytest.raises(ValueError, match="kind"):
        FrequencyCurve("x", f, f, kind="dotted")


# ----------------------------------------------------------------------------- in a browser
def test_page_fits_the_window_and_every_image_loads(page_layout, tmp_path):
    files = _sample_report().files()
    path = tmp_path / "report.html"
    path.write_bytes(files["report.html"])
    for width in (1400, 900):
        layout = page_layout(path, width)
        assert layout["images"] == 1 and layout["broken"] == [], layout
        assert layout["scrollWidth"] <= layout["clientWidth"], layout
        assert layout["wide"] == [], layout


def test_a_table_too_wide_to_wrap_scrolls_inside_the_page(page_layout, tmp_path):
    report = Report("Too wide")
    report.table(tuple(f"c{i}" for i in range(40)), [tuple("123456.789" for _ in range(40))])
    path = tmp_path / "wide.html"
    path.write_bytes(report.files()["report.html"])
    layout = page_layout(path, 900)
    assert layout["scrollWidth"] <= layout["clientWidth"], layout  # the page does not widen ...
    assert any(item.startswith("TABLE") for item in layout["wide"])  # ... and the probe still names the table


def test_layout_probe_catches_overflow_and_broken_images(page_layout, tmp_path):
    # the check itself can fail: a page wider than the window and an image that does not decode
    path = tmp_path / "bad.html"
    path.write_text('<!DOCTYPE html><html><body><div style="width:3000px">wide</div>'
                    '<img alt="broken" src="data:image/png;base64,AAAA"></body></html>', encoding="utf-8")
    layout = page_layout(path, 1400)
    assert layout["scrollWidth"] > layout["clientWidth"]
    assert layout["broken"] == ["broken"] and any(item.startswith("DIV") for item in layout["wide"])
