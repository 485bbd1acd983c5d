"""The classical baselines beside the paper's controllers, and the claims checked against the best of them.

Reproduce simulates, besides the paper's four controllers, the skyhook family
(two-state and continuous skyhook, hybrid, SH-ADD), each with the ideal body
velocity and with the one a car can estimate (integrated accelerometer,
:mod:`controllers.estimators`), with gains tuned on other roads
(:mod:`experiments.baseline_tuning`), and H-infinity designs whose K measures
what those laws measure (fair designs, direct scheme). This module holds

* :data:`CLASSICAL_FAMILY`: those controller entries (labels, builders, config);
* :func:`best_causal`: the best *classical* causal law on one metric of one road
  (every simulated law that is neither an H-infinity design nor a non-causal
  bound), optionally restricted to laws a production car can run;
* :func:`evaluate_against_best_causal`: every paper claim re-checked with the
  best causal law in the comparison (rules there), computed from the numbers;
* :func:`fair_comparison`: per road and metric, whether an H-infinity design
  with given information beats the best classical law with that information;
* :func:`add_report_sections`: the report's sections about all this.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["CLASSICAL_FAMILY", "FAIR_DESIGNS", "ControllerEntry", "FairComparison", "ReferenceVerdict",
           "add_report_sections", "best_causal", "evaluate_against_best_causal", "fair_comparison"]

#: Verdict words (the same as the paper claims' verdicts).
HOLDS, DIRECTION_ONLY, DOES_NOT_HOLD = "holds", "direction only", "does not hold"
#: The two metrics the paper ranks on.
RMS, AP = "rms_accel", "absorbed_power_paper"


@dataclass(frozen=True)
class ControllerEntry:
    """One labelled controller of the comparison.

    Attributes
    ----------
    label : str
        Label in results.json.
    display : str
        Name in tables and legends.
    name : str
        Registry name (``controllers.build``), or ``"hinf"``.
    params : Mapping
        Registry parameters (for config.json; H-infinity entries add their design).
    classical : bool
        A candidate for the best causal law (not an H-infinity design, not a bound).
    causal : bool
        Uses only past and present information (False for a preview/optimal bound).
    vehicles : tuple of str
        Design vehicles it runs on (empty: all).
    design : str or None
        For a fair H-infinity entry: the shipped weights-file name per vehicle is
        :data:`FAIR_DESIGNS` ``[vehicle][label]``; the scheme is ``params["scheme"]``.
    tuned : str or None
        Registry name whose tuned gains (:func:`experiments.baseline_tuning.load_gains`)
        are merged into ``params`` for the ``params["body_velocity"]`` source.
    figure : bool
        Drawn in the comparison figures (the others are tabulated only).
    """

    label: str
    display: str
    name: str
    params: Mapping[str, Any] = field(default_factory=dict)
    classical: bool = True
    causal: bool = True
    vehicles: tuple[str, ...] = ()
    design: str | None = None
    tuned: str | None = None
    figure: bool = False

    def runs_on(self, vehicle: str) -> bool:
        """True if the entry is simulated on ``vehicle`` (a fair design only where one is shipped)."""
        if self.design is not None and self.design not in FAIR_DESIGNS.get(vehicle, {}):
            return False
        return not self.vehicles or vehicle in self.vehicles

    def resolved_params(self, vehicle: str, gains: Mapping[str, Any]) -> dict[str, Any]:
        """``params`` with the tuned gains of ``vehicle`` merged in."""
        params = dict(self.params)
        if self.tuned is not None:
            source = params.get("body_velocity", "ideal")
            try:
                params.update(gains[vehicle][self.tuned][source])
            except KeyError:
                raise ValueError(f"no tuned gains for {self.tuned} ({source} v_s) on {vehicle} in the baseline "
                                 "gains file; run python -m experiments.baseline_tuning") from None
        return params


_EST = {"body_velocity": "estimated"}
#: The skyhook family and the fair H-infinity designs, as reproduce runs them.
CLASSICAL_FAMILY: tuple[ControllerEntry, ...] = (
    ControllerEntry("Skyhook", "skyhook (ideal v_s)", "skyhook", {}),
    ControllerEntry("Skyhook_est", "skyhook (est. v_s)", "skyhook", _EST),
    ControllerEntry("SkyhookC_cmax", "cont. skyhook c_sky=c_max (ideal v_s)", "skyhook_continuous", {}),
    ControllerEntry("SkyhookC", "cont. skyhook tuned (ideal v_s)", "skyhook_continuous", {"body_velocity": "ideal"},
                    tuned="skyhook_continuous"),
    ControllerEntry("SkyhookC_est", "cont. skyhook tuned (est. v_s)", "skyhook_continuous", _EST,
                    tuned="skyhook_continuous", figure=True),
    ControllerEntry("Hybrid", "hybrid tuned (ideal v_s)", "hybrid", {"body_velocity": "ideal"}, tuned="hybrid",
                    vehicles=("quarter_car",)),
    ControllerEntry("Hybrid_est", "hybrid tuned (est. v_s)", "hybrid", _EST, tuned="hybrid"),
    ControllerEntry("SH_ADD", "SH-ADD tuned (ideal v_s)", "sh_add", {"body_velocity": "ideal"}, tuned="sh_add",
                    vehicles=("quarter_car",)),
    ControllerEntry("SH_ADD_est", "SH-ADD tuned (est. v_s)", "sh_add", _EST, tuned="sh_add"),
    ControllerEntry("Hinf_as", "H∞ direct, K measures a_s (fair)", "hinf", {"scheme": "direct"}, classical=False,
                    design="as"),
    ControllerEntry("Hinf_vs", "H∞ direct, K measures v_s (fair, ideal)", "hinf", {"scheme": "direct"},
                    classical=False, design="vs"),
)
#: Fair H-infinity weights files (synthesis/designs/<name>.yaml) per vehicle and entry ``design`` key.
FAIR_DESIGNS: dict[str, dict[str, str]] = {
    "quarter_car": {"as": "quarter_car_as", "vs": "quarter_car_vs"},
    "six_axle": {"vs": "six_axle_vs"},
}


def build_entry(entry: ControllerEntry, plant: Any, damper: Any, vehicle: str, gains: Mapping[str, Any],
                records: Mapping[str, Any]) -> Any:
    """The controller of ``entry`` on ``plant`` (``records``: fair-design key -> ControllerRecord)."""
    import controllers
    from controllers.hinf import HinfDirect, HinfModelFollowing

    if entry.design is not None:
        record = records[entry.design]
        scheme = entry.params.get("scheme", "direct")
        return (HinfDirect if scheme == "direct" else HinfModelFollowing)(plant, damper, record)
    return controllers.build(entry.name, entry.resolved_params(vehicle, gains), plant, damper)


# ----------------------------------------------------------------------------- best causal law
def best_causal(metrics: Mapping[str, Mapping[str, float]], metric: str, candidates: Sequence[str],
                exclude: Sequence[str] = ()) -> tuple[str, float] | None:
    """``(label, value)`` of the lowest ``metric`` among ``candidates`` present in ``metrics``, not in ``exclude``.

    Ties go to the first candidate in ``candidates`` order. None if no candidate has the metric.
    """
    values = [(label, metrics[label][metric]) for label in candidates
              if label not in exclude and label in metrics and metric in metrics[label]]
    if not values:
        return None
    return min(values, key=lambda item: item[1])


@dataclass(frozen=True)
class ReferenceVerdict:
    """A paper claim re-checked with the best causal law in the comparison.

    Attributes
    ----------
    claim_key : str
    road : str
    reference : str
        Label of the best classical causal law (other than the claim's subject) on the claim's metric.
    verdict : {"holds", "direction only", "does not hold"}
    measured : float or None
        ``1 - subject / reference`` for improvement claims.
    explanation : str
    """

    claim_key: str
    road: str
    reference: str
    verdict: str
    measured: float | None
    explanation: str


def evaluate_against_best_causal(metrics: Mapping[str, Mapping[str, float]], claims: Sequence[Any], vehicle: str,
                                 road: str, candidates: Sequence[str], paper_controllers: Sequence[str],
                                 display: Callable[[str], str] = str,
                                 metrics_checked: Sequence[str] = (RMS, AP)) -> list[ReferenceVerdict]:
    """Every comfort claim about ``vehicle`` with the best classical causal law ``B`` added to its comparison.

    Only claims on ``metrics_checked`` (the paper's two comfort numbers) are re-checked: the best
    causal law is best on a comfort metric; on e.g. switches per second it would be the passive damper.

    ``B`` is the lowest of ``candidates`` on the claim's metric, the claim's
    subject excluded. Rules (``S`` the subject; lower is better):

    * ``best`` holds iff ``S`` is strictly lowest of the paper's controllers and ``S < B``;
    * ``worst`` holds iff ``S`` is strictly highest of the paper's controllers and ``S > B``;
    * ``better`` (than ``others``) holds iff ``S`` is lower than each of ``others`` and ``B``;
    * ``improvement`` by ``x`` over ``others[0]``: re-posed over ``B``: holds iff
      ``1 - S / B >= x - 0.005``, direction only iff ``0 < 1 - S / B`` but smaller, else does not hold;
    * ``order``: holds iff the paper's controllers are in the claimed order and its
      first is lower than ``B`` (``B`` excluding that first).

    Claims whose metric no candidate has are skipped.
    """
    verdicts = []
    for claim in claims:
        if claim.vehicle != vehicle or claim.metric not in metrics_checked:
            continue
        metric = claim.metric
        value = {label: metrics[label][metric] for label in paper_controllers
                 if label in metrics and metric in metrics[label]}
        leader = claim.others[0] if claim.kind == "order" else claim.subject
        best = best_causal(metrics, metric, candidates, exclude=(leader,))
        if best is None or leader not in value:
            continue
        reference, b = best
        s = value[leader]
        measured = None
        if claim.kind == "best":
            ok = all(s < v for k, v in value.items() if k != leader) and s < b
            text = f"{display(leader)} {s:.4g} vs best causal {display(reference)} {b:.4g}"
        elif claim.kind == "worst":
            ok = all(s > v for k, v in value.items() if k != leader) and s > b
            text = f"{display(leader)} {s:.4g} vs best causal {display(reference)} {b:.4g}"
        elif claim.kind == "better":
            ok = all(s < value[o] for o in claim.others if o in value) and s < b
            text = f"{display(leader)} {s:.4g} vs best causal {display(reference)} {b:.4g}"
        elif claim.kind == "improvement":
            measured = 1.0 - s / b
            verdict = HOLDS if measured >= claim.claimed - 0.005 else DIRECTION_ONLY if measured > 0 else DOES_NOT_HOLD
            change = "lower" if measured > 0 else "higher"
            text = (f"{display(leader)} {s:.4g} vs best causal {display(reference)} {b:.4g}: "
                    f"{abs(measured) * 100:.1f} % {change} (claimed {claim.claimed * 100:.0f} % lower than "
                    f"{display(claim.others[0])})")
            verdicts.append(ReferenceVerdict(claim.key, road, reference, verdict, measured, text))
            continue
        elif claim.kind == "order":
            ordered = sorted(value, key=value.get)
            ok = tuple(ordered) == tuple(claim.others) and len(set(value.values())) == len(value) and s < b
            text = (" < ".join(f"{display(k)} {value[k]:.4g}" for k in ordered)
                    + f"; best causal {display(reference)} {b:.4g}")
        else:
            raise ValueError(f"unknown claim kind {claim.kind!r}")
        verdicts.append(ReferenceVerdict(claim.key, road, reference, HOLDS if ok else DOES_NOT_HOLD, measured, text))
    return verdicts


# ----------------------------------------------------------------------------- fair comparison
@dataclass(frozen=True)
class FairComparison:
    """An H-infinity design against the best classical law with the same information, on one road and metric.

    Attributes
    ----------
    road : str
    metric : str
    hinf : str
        H-infinity label.
    hinf_value : float
    reference : str
        Best classical law whose information is within ``allowed``.
    reference_value : float
    information : str
        Which information both may use.
    """

    road: str
    metric: str
    hinf: str
    hinf_value: float
    reference: str
    reference_value: float
    information: str

    @property
    def beats(self) -> bool:
        return self.hinf_value < self.reference_value

    @property
    def relative(self) -> float:
        """``hinf / reference - 1`` (negative: H-infinity better)."""
        return self.hinf_value / self.reference_value - 1.0


def fair_comparison(metrics: Mapping[str, Mapping[str, float]], information: Mapping[str, Any], road: str,
                    hinf: str, classical: Sequence[str], metrics_checked: Sequence[str] = (RMS, AP)
                    ) -> list[FairComparison]:
    """``hinf`` against the best of ``classical`` that reads no more than ``hinf`` does.

    ``information``: label -> :class:`controllers.base.InformationStructure`. A classical law qualifies if
    it needs the road only when ``hinf`` does and each of its signals is one ``hinf`` reads, or the ideal
    body velocity ``v_s`` when ``hinf`` reads ``v_s`` (a law reading ``v_u`` qualifies with ``v_s`` and
    ``v_def``: ``v_u = v_s - v_def``).
    """
    if hinf not in metrics:
        return []
    own = information[hinf]
    readable = set(own.signals)
    if {"v_s", "v_def"} <= readable:
        readable.add("v_u")
    allowed = [label for label in classical if label in metrics and label in information
               and (own.road or not information[label].road) and set(information[label].signals) <= readable]
    found = []
    for metric in metrics_checked:
        best = best_causal(metrics, metric, allowed)
        if best is None or metric not in metrics[hinf]:
            continue
        found.append(FairComparison(road, metric, hinf, metrics[hinf][metric], best[0], best[1],
                                    own.describe()))
    return found


# ----------------------------------------------------------------------------- report
def add_report_sections(report: Any, output: Any) -> None:
    """Add to ``report`` (an :class:`experiments.report.Report`) the sections about the baselines.

    What every controller measures, the classical baselines' ratios to passive, the best causal law per
    road, the paper's claims against it, and the fair H-infinity comparison. Nothing if the run had no
    baselines (``--no-baselines``).
    """
    from experiments.report import verdict_cell

    outcomes = [o for o in output.outcomes if getattr(o, "reference_verdicts", ())]  # where the baselines ran
    if not outcomes:
        return
    display = output.display

    # -- information structure
    info_section = report.section("What every controller measures")
    info_section.paragraph(
        "Signals each law reads from the simulated vehicle (per corner), declared by the law "
        "(`Controller.information()`, checked by `tests/test_information.py`). *Production* means every input is "
        "a sensor a production semi-active car has (body accelerometer, ride-height sensor and its rate); the "
        "ideal body velocity v_s and the road under the wheels are idealizations.")
    seen: dict[str, Any] = {}
    for outcome in outcomes:
        for label, info in outcome.information.items():
            seen.setdefault(label, info)
    info_section.table(("controller", "reads", "road", "ideal signals", "production", "classical"),
                       [(display(label), info.describe(), "yes" if info.road else "no",
                         ", ".join(info.ideal) or "-", "yes" if info.production else "no",
                         "yes" if label in output.classical_labels else "no")
                        for label, info in seen.items()])

    # -- the issue's table: ratios to passive
    ratios = report.section("Classical baselines against H∞ (ratios to passive)")
    ratios.paragraph("RMS body acceleration / absorbed power, each divided by passive's on the same road (lower is "
                     "better). Tuned gains: chosen on other roads (`experiments/baseline_gains.yaml`, written by "
                     "`python -m experiments.baseline_tuning`, which records the grid and every score).")
    columns = [label for label in ("SkyhookC_est", "SkyhookC", "SkyhookC_cmax", "PDD", "Hinf", "Hinf_as", "Hinf_vs")
               if any(label in o.metrics for o in outcomes)]
    rows = []
    for outcome in outcomes:
        m, passive = outcome.metrics, outcome.metrics["Passive"]
        rows.append((f"{outcome.scenario.vehicle} / {outcome.scenario.road_name}",
                     *(f"{m[label][RMS] / passive[RMS]:.3f} / {m[label][AP] / passive[AP]:.3f}" if label in m
                       else "-" for label in columns)))
    ratios.table(("vehicle / road", *map(display, columns)), rows)

    # -- best causal law
    best = report.section("The best causal law per road")
    rows = []
    for outcome in outcomes:
        for metric in (RMS, AP):
            every = best_causal(outcome.metrics, metric, output.classical_labels)
            production = best_causal(outcome.metrics, metric, [
                label for label in output.classical_labels
                if label in outcome.information and outcome.information[label].production])
            hinf = outcome.metrics.get("Hinf", {}).get(metric)
            rows.append((f"{outcome.scenario.vehicle} / {outcome.scenario.road_name}", metric,
                         f"{display(every[0])} {every[1]:.4g}", f"{display(production[0])} {production[1]:.4g}",
                         "-" if hinf is None else f"{hinf:.4g} ({(hinf / every[1] - 1) * 100:+.1f} %)"))
    best.table(("vehicle / road", "metric", "best classical causal law", "best with production sensors",
                "H∞ (paper scheme) vs best"), rows,
               caption="Classical: every simulated law except the H∞ designs (Passive, ADD, PDD and the skyhook "
                       "family).")

    # -- verdicts against the best causal law
    claims = report.section("The paper's claims against the best causal law")
    claims.paragraph("Each comfort claim re-checked with the best classical causal law (other than the claim's "
                     "subject, on the claim's metric) added to its comparison; an improvement claim over PDD is "
                     "re-posed over that law (rules: `experiments.baselines.evaluate_against_best_causal`). The "
                     "verdict on the paper's four controllers alone follows in brackets.")
    for vehicle in dict.fromkeys(o.scenario.vehicle for o in outcomes):
        own = [o for o in outcomes if o.scenario.vehicle == vehicle]
        keys = list(dict.fromkeys(v.claim_key for o in own for v in o.reference_verdicts))
        rows = []
        for key in keys:
            cells = []
            for o in own:
                plain = next((v for v in o.verdicts if v.claim.key == key), None)
                ref = next((v for v in o.reference_verdicts if v.claim_key == key), None)
                cells.append("-" if ref is None else verdict_cell(
                    ref.verdict, f"{ref.explanation} [paper's set: {plain.verdict if plain else '-'}]"))
            rows.append((f"{key} (vs best causal)", *cells))
        claims.table(("claim", *(o.scenario.road_name for o in own)), rows, caption=vehicle)

    # -- fair H-infinity
    fair = report.section("H∞ with the same information as the best causal law")
    fair.paragraph("Each H∞ design that reads the real vehicle against the best classical law that reads no more "
                   "than it does (a law reading v_u counts as reading v_s and v_def). The paper's model-following "
                   "H∞ reads the road instead, which no classical law does, so it has no fair classical counterpart "
                   "here.")
    rows = []
    for outcome in outcomes:
        for hinf in ("Hinf_direct", "Hinf_as", "Hinf_vs"):
            found = {c.metric: c for c in fair_comparison(outcome.metrics, outcome.information,
                                                           outcome.scenario.road_name, hinf, output.classical_labels)}
            if not found:
                continue
            cells = []
            for metric in (RMS, AP):
                c = found.get(metric)
                cells.append("-" if c is None else verdict_cell(
                    "beats" if c.beats else "does not beat",
                    f"{display(c.reference)}: {c.hinf_value:.4g} vs {c.reference_value:.4g} "
                    f"({c.relative * 100:+.1f} %)", tone="good" if c.beats else "bad"))
            rows.append((f"{outcome.scenario.vehicle} / {outcome.scenario.road_name}", display(hinf),
                         outcome.information[hinf].describe(), *cells))
    fair.table(("vehicle / road", "H∞ design", "reads", "RMS accel vs best classical with that information",
                "absorbed power vs best classical with that information"), rows)
