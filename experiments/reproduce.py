"""``semiactive reproduce``: the paper's comparison (Tables 1 and 2, Figures 5-12) on this toolkit.

What runs
---------
* H-infinity controllers are synthesized from the shipped weights files
  (``synthesis/designs/quarter_car.yaml``, ``six_axle.yaml``; cached by the
  SHA-256 of the file, :mod:`experiments.cache`).
* Controllers: Passive (5000 N s/m), ADD, PDD (corrected eq. 6), H-infinity in
  the paper's model-following scheme (Figure 4, continuous K), and, beyond the
  paper, H-infinity in the direct clipped scheme.
* Scenarios: the quarter car on the stand-in of the paper's Figure 5 road and
  the 6-axle vehicle on the stand-in of its Figure 9 roads (5 s, as the paper),
  both on an ISO 8608 class C road at 20 m/s, and the 6-axle vehicle on the
  Figure 9 stand-in at both ends of the pitch/roll inertia band (the paper
  gives no inertias; K and its model P_m keep the nominal inertias there).
* The paper's claims (rankings, the H-infinity vs PDD improvements) are
  evaluated from the simulated numbers (:func:`evaluate_claims`), never
  written by hand.

:func:`reproduce` returns everything in memory (:class:`ReproduceOutput`);
:mod:`experiments.commands.reproduce` writes it.
:mod:`experiments.reproduce_report` writes ``report.md`` and ``report.html``
with the shared builder :mod:`experiments.report`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from experiments.claims import (CLAIMS, CONTROLLER_DISPLAY, PAPER_TABLES, ClaimVerdict, PaperClaim, evaluate_claims)
from experiments.claims import controller_name as _name
from experiments.baselines import CLASSICAL_FAMILY, FAIR_DESIGNS, ControllerEntry
from experiments.results import ExperimentResults, RunRecord, make_results, results_json

__all__ = [
    "CLAIMS", "CONTROLLER_DISPLAY", "PAPER_TABLES", "ClaimVerdict", "ControllerInfo", "PaperClaim",
    "ReproduceOutput", "ReproduceSettings", "Scenario", "ScenarioOutcome", "evaluate_claims", "reproduce",
]

# ----------------------------------------------------------------------------- settings
#: Shipped weights files per vehicle.
SHIPPED_DESIGNS = {"quarter_car": "quarter_car", "six_axle": "six_axle"}
#: Further H-infinity controllers: results.json label -> (vehicle, shipped weights name, scheme); the label's
#: design runs beside the shipped H-inf. The *_tuned ones were found by a shipped tune file
#: (experiments/configs/tune/); Hinf_mixed is the mixed H2/H-inf design (synthesis.mixed, issue 10), Hinf_mixed_tuned
#: a mixed design tuned in the direct scheme (experiments/configs/tune/quarter_car_mixed_direct.yaml),
#: Hinf_direct_tuned_six_axle the 6-axle design tuned in the direct scheme (six_axle_direct_refine.yaml).
TUNED_DESIGNS = {
    "Hinf_tuned": ("quarter_car", "quarter_car_tuned", "model_following"),
    "Hinf_direct_tuned": ("quarter_car", "quarter_car_tuned_direct", "direct"),
    "Hinf_mixed_tuned": ("quarter_car", "quarter_car_tuned_mixed", "direct"),
    "Hinf_tuned_six_axle": ("six_axle", "six_axle_tuned", "model_following"),
    "Hinf_direct_tuned_six_axle": ("six_axle", "six_axle_tuned_direct", "direct"),
    "Hinf_mixed": ("quarter_car", "quarter_car_mixed", "model_following"),
}


def shipped_tuned_designs() -> dict[str, Path]:
    """The tuned weights files of :data:`TUNED_DESIGNS` that are shipped, by label."""
    from synthesis.design import shipped_design, shipped_designs

    available = set(shipped_designs())
    return {label: shipped_design(name) for label, (_, name, _) in TUNED_DESIGNS.items() if name in available}


@dataclass(frozen=True)
class ReproduceSettings:
    """What :func:`reproduce` simulates and how.

    Attributes
    ----------
    quick : bool
        Short roads and coarse steps (1 s, dt = 0.25 ms, ISO roads 20 m), for tests.
    duration : float
        Simulated time [s] (5 s as in the paper; 1 s quick).
    dt : float
        Integration step [s] (1e-4; 2e-4 quick).
    controller_dt : float
        Controller sample period [s] (1e-3).
    iso_length : float
        Length of the ISO 8608 roads [m] (100 m: 5 s at 20 m/s).
    engine : {"casadi", "numpy"}
    use_cache : bool
        Read and write the controller cache.
    cache_dir : Path or None
        Cache folder (None: :func:`experiments.cache.cache_directory`).
    designs : Mapping[str, Path]
        Weights file per vehicle (default: the shipped ones).
    tuned_designs : Mapping[str, Path]
        Tuned weights file per label of :data:`TUNED_DESIGNS` (default: the
        shipped ones that exist), simulated in the label's scheme beside the
        shipped H∞ on that vehicle; the claims are checked for the shipped
        and for the vehicle's tuned design in the paper's scheme.
    inertia_band : bool
        Also run the 6-axle vehicle at both ends of the inertia band.
    baselines : bool
        Also run the classical baselines and fair H-infinity designs
        (:data:`experiments.baselines.CLASSICAL_FAMILY`) on the design
        vehicles' scenarios (not the inertia band) and check the claims
        against the best causal law.
    bound : bool
        Also compute the clairvoyant semi-active optimum and the active lower
        bound of every design-vehicle scenario, and the preview MPC on the
        quarter car (:mod:`experiments.bound.reproduce_section`; minutes per
        scenario, so off by default).
    bound_vehicles : tuple of str
        With ``bound``: the design vehicles whose scenarios get the bound (empty: every one).
    """

    quick: bool = False
    duration: float = 5.0
    dt: float = 1e-4
    controller_dt: float = 1e-3
    iso_length: float = 100.0
    engine: str = "casadi"
    use_cache: bool = True
    cache_dir: Path | None = None
    designs: Mapping[str, Path] = field(default_factory=dict)
    tuned_designs: Mapping[str, Path] = field(default_factory=dict)
    fair_designs: Mapping[str, Path] = field(default_factory=dict)
    inertia_band: bool = True
    baselines: bool = True
    bound: bool = False
    bound_vehicles: tuple[str, ...] = ()

    @classmethod
    def create(cls, *, quick: bool = False, designs: Mapping[str, str | os.PathLike] | None = None,
               **fields: Any) -> ReproduceSettings:
        """Defaults for a full or ``quick`` run.

        ``designs`` overrides weights files by name: a vehicle (``quarter_car``,
        ``six_axle``: its shipped H-infinity design), a fair design of
        :data:`experiments.baselines.FAIR_DESIGNS` (``six_axle_vs``, ...) or a
        tuned design of :data:`TUNED_DESIGNS` (``quarter_car_tuned``, ...).
        """
        from synthesis.design import shipped_design

        resolved = {vehicle: shipped_design(name) for vehicle, name in SHIPPED_DESIGNS.items()}
        fair = {name: shipped_design(name) for names in FAIR_DESIGNS.values() for name in names.values()}
        tuned = dict(fields.pop("tuned_designs", shipped_tuned_designs()))
        tuned_labels = {name: label for label, (_, name, _) in TUNED_DESIGNS.items()}
        for name, path in dict(designs or {}).items():
            if name not in resolved and name not in fair and name not in tuned_labels:
                raise ValueError(f"designs: unknown design {name!r}; valid: vehicles {', '.join(resolved)}, "
                                 f"fair designs {', '.join(sorted(fair))}, tuned designs "
                                 f"{', '.join(sorted(tuned_labels))}")
            if not Path(path).is_file():
                raise ValueError(f"designs[{name}]: no such weights file {str(path)!r}")
            if name in resolved:
                resolved[name] = Path(path)
            elif name in fair:
                fair[name] = Path(path)
            else:
                tuned[tuned_labels[name]] = Path(path)
        # quick dt 2e-4: the mixed H2/H-inf design's K has a ~950 rad/s pole, too fast for 2.5e-4
        base = dict(duration=1.0, dt=2e-4, iso_length=20.0) if quick else {}
        fields.setdefault("fair_designs", fair)
        settings = cls(quick=quick, designs=resolved, tuned_designs=tuned, **{**base, **fields})
        settings.validate()
        return settings

    def validate(self) -> None:
        for name in ("duration", "dt", "controller_dt", "iso_length"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.engine not in ("casadi", "numpy"):
            raise ValueError(f"engine must be 'casadi' or 'numpy', got {self.engine!r}")
        unknown = [v for v in self.bound_vehicles if v not in SHIPPED_DESIGNS]
        if unknown:
            raise ValueError(f"bound_vehicles: unknown vehicle(s) {', '.join(map(repr, unknown))}; valid: "
                             f"{', '.join(SHIPPED_DESIGNS)}")

    def to_json(self) -> dict[str, Any]:
        return {"quick": self.quick, "duration": self.duration, "dt": self.dt, "controller_dt": self.controller_dt,
                "iso_length": self.iso_length, "engine": self.engine, "use_cache": self.use_cache,
                "cache_dir": None if self.cache_dir is None else str(self.cache_dir),
                "designs": {k: str(v) for k, v in self.designs.items()},
                "tuned_designs": {k: str(v) for k, v in self.tuned_designs.items()},
                "fair_designs": {k: str(v) for k, v in self.fair_designs.items()}, "inertia_band": self.inertia_band,
                "baselines": self.baselines, "bound": self.bound, "bound_vehicles": list(self.bound_vehicles)}


# ----------------------------------------------------------------------------- scenarios
@dataclass(frozen=True)
class Scenario:
    """One vehicle on one road, with every controller.

    Attributes
    ----------
    vehicle : str
        Vehicle name in results.json.
    design_vehicle : str
        Which H-infinity design (and paper table) it belongs to.
    plant : QuarterCar or MultiAxleVehicle
    road : road object
    road_name : str
    paper_table : str or None
        ``"Table 1"`` / ``"Table 2"`` if this is the paper's scenario.
    paper_figures : Mapping[str, int]
        Figure name -> the paper's figure number it corresponds to.
    description : str
    """

    vehicle: str
    design_vehicle: str
    plant: Any
    road: Any
    road_name: str
    paper_table: str | None
    paper_figures: Mapping[str, int]
    description: str


def scenarios(settings: ReproduceSettings) -> list[Scenario]:
    """The vehicles x roads of the job."""
    from plants import (PAPER_PITCH_INERTIA_BAND, PAPER_ROLL_INERTIA_BAND, ISO8608Road, MultiAxleVehicle,
                        QuarterCar, paper_figure5_road, paper_figure9_road)

    car, truck = QuarterCar.paper(), MultiAxleVehicle.paper_six_axle()
    iso = dict(road_class="C", length=settings.iso_length, speed=20.0)
    fade = min(2.0, settings.iso_length / 4)
    found = [
        Scenario("quarter_car", "quarter_car", car, paper_figure5_road(), "paper_figure5", "Table 1",
                 {"road": 5, "body_displacement": 6, "body_acceleration": 7, "absorbed_power": 8},
                 "quarter car on the stand-in of the paper's Figure 5 road (10 m/s)"),
        Scenario("quarter_car", "quarter_car", car,
                 ISO8608Road(**iso, seed=1, fade_length=fade, name="iso8608_C"), "iso8608_C", None, {},
                 "quarter car on an ISO 8608 class C road at 20 m/s"),
        Scenario("quarter_car", "quarter_car", car,
                 ISO8608Road(road_class="B", length=settings.iso_length * 0.6, speed=12.0, seed=3,
                             fade_length=fade, name="iso8608_B_12"), "iso8608_B_12", None, {},
                 "quarter car on an ISO 8608 class B road at 12 m/s"),
        Scenario("six_axle", "six_axle", truck, paper_figure9_road(), "paper_figure9", "Table 2",
                 {"road": 9, "body_displacement": 10, "body_acceleration": 11, "absorbed_power": 12},
                 "6-axle vehicle on the stand-in of the paper's Figure 9 roads (10 m/s)"),
        Scenario("six_axle", "six_axle", truck,
                 ISO8608Road(**iso, seed=2, fade_length=fade, right_track="coherent", name="iso8608_C_coherent"),
                 "iso8608_C_coherent", None, {},
                 "6-axle vehicle on an ISO 8608 class C road at 20 m/s, coherent left/right tracks"),
    ]
    if settings.inertia_band:
        for end, index in (("low", 0), ("high", 1)):
            pitch, roll = PAPER_PITCH_INERTIA_BAND[index], PAPER_ROLL_INERTIA_BAND[index]
            found.append(Scenario(
                f"six_axle_inertia_{end}", "six_axle", MultiAxleVehicle.paper_six_axle(pitch, roll),
                paper_figure9_road(), "paper_figure9", None, {},
                f"6-axle vehicle, pitch/roll inertia {pitch:.3g}/{roll:.3g} kg m^2 (the band's {end} end), "
                f"Figure 9 stand-in; K and P_m keep the nominal inertias"))
    return found


# ----------------------------------------------------------------------------- outcome
@dataclass(frozen=True)
class ControllerInfo:
    """The H-infinity controller of one design vehicle, for the report.

    Attributes
    ----------
    vehicle : str
    weights_path : str
    weights_sha256 : str
    cache_hit : bool
    seconds : float
        Time to synthesize or read it [s].
    cache_entry : str or None
    summary : dict
        :func:`experiments.cache.certificate_summary` (gamma, gamma_opt,
        certified norm, certificate stability margin, ...).
    model_loop_margin : float
        ``-max Re`` of the poles of the K-P_m loop the model-following
        scheme runs [1/s].
    model_loop_fastest : float
        Largest pole magnitude of that loop [rad/s].
    c_nom : list of float
    weights_text : str
        The exact weights text the controller was synthesized from (from the record).
    """

    vehicle: str
    weights_path: str
    weights_sha256: str
    cache_hit: bool
    seconds: float
    cache_entry: str | None
    summary: Mapping[str, Any]
    model_loop_margin: float
    model_loop_fastest: float
    c_nom: tuple[float, ...]
    weights_text: str = ""


@dataclass(frozen=True)
class ScenarioOutcome:
    """Metrics and figures of one scenario.

    Attributes
    ----------
    scenario : Scenario
    metrics : Mapping[str, Mapping[str, float]]
        Controller label -> metric name -> value.
    figures : Mapping[str, str]
        Figure name -> relative PNG path.
    saturation : Mapping[str, float]
        Controller label -> fraction of samples with the realized coefficient
        at c_min or c_max.
    verdicts : tuple of ClaimVerdict
        The claims about this scenario's design vehicle, checked on it.
    frequency : tuple of experiments.report_figures.FrequencyCurve
        Curves of the report's frequency-domain figure (the paper's scenarios
        only; :func:`experiments.reproduce_report.frequency_curves`).
    information : Mapping[str, controllers.base.InformationStructure]
        Controller label -> what it reads.
    reference_verdicts : tuple of experiments.baselines.ReferenceVerdict
        The claims checked against the best causal law (empty without baselines).
    tuned_verdicts : Mapping[str, tuple of ClaimVerdict]
        Label of each simulated tuned H-infinity design (the paper's scheme
        first) -> the same claims with it in the place of the shipped one
        (:func:`tuned_claim_sets`; empty when no tuned design is simulated).
    """

    scenario: Scenario
    metrics: Mapping[str, Mapping[str, float]]
    figures: Mapping[str, str]
    saturation: Mapping[str, float]
    verdicts: tuple[ClaimVerdict, ...]
    frequency: tuple[Any, ...] = ()
    information: Mapping[str, Any] = field(default_factory=dict)
    reference_verdicts: tuple[Any, ...] = ()
    tuned_verdicts: Mapping[str, tuple[ClaimVerdict, ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class ReproduceOutput:
    """Everything the job produces, in memory.

    Attributes
    ----------
    settings : ReproduceSettings
    outcomes : tuple of ScenarioOutcome
    controllers : Mapping[str, ControllerInfo]
    results : ExperimentResults
        The results.json contents.
    config : dict
        The resolved configuration (also in results.json).
    files : dict[str, bytes]
        Relative path -> contents (results.json, config.json, figures, reports).
    timings : dict[str, float]
        Seconds spent per phase.
    labels : Mapping[str, str]
        Controller label -> display name (every simulated label).
    classical_labels : tuple of str
        Labels that are candidates for the best causal law.
    """

    settings: ReproduceSettings
    outcomes: tuple[ScenarioOutcome, ...]
    controllers: Mapping[str, ControllerInfo]
    results: ExperimentResults
    config: dict
    files: dict[str, bytes]
    timings: dict[str, float]
    labels: Mapping[str, str] = field(default_factory=dict)
    classical_labels: tuple[str, ...] = ()
    robustness: Mapping[str, Any] = field(default_factory=dict)

    def display(self, label: str) -> str:
        """Display name of a controller label."""
        return self.labels.get(label) or _name(label)


def _describe(value: Any) -> Any:
    """JSON description of a parameter dataclass (public init fields, recursively)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        document = {"type": type(value).__name__}
        for item in dataclasses.fields(value):
            if item.init and not item.name.startswith("_"):
                document[item.name] = _describe(getattr(value, item.name))
        return document
    if isinstance(value, (list, tuple)):
        return [_describe(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


#: The paper's controllers and the direct H-infinity (labels, registry names, parameters). An
#: H-infinity entry without ``design`` uses the vehicle's shipped (or ``designs``) weights file.
PAPER_ENTRIES: tuple[ControllerEntry, ...] = (
    ControllerEntry("Passive", "Passive", "passive", {"c": 5000.0}, figure=True),
    ControllerEntry("ADD", "ADD", "add", {}, figure=True),
    ControllerEntry("PDD", "PDD", "pdd", {}, figure=True),
    ControllerEntry("Hinf", CONTROLLER_DISPLAY["Hinf"], "hinf", {"scheme": "model_following", "discretize": None},
                    classical=False, figure=True),
    ControllerEntry("Hinf_direct", CONTROLLER_DISPLAY["Hinf_direct"], "hinf", {"scheme": "direct", "discretize": None},
                    classical=False, figure=True),
)


#: Optimal-control peers run beside the paper's laws (issue 9): the clipped-optimal LQ law (Tseng & Hedrick,
#: :mod:`controllers.lq`, default weights, full state measured) -- a causal law, not a classical candidate.
OPTIMAL_CONTROL_ENTRIES: tuple[ControllerEntry, ...] = (
    ControllerEntry("LQ", "clipped LQ", "lq", {}, classical=False),
)


def controller_entries(settings: ReproduceSettings, scenario: Scenario) -> tuple[ControllerEntry, ...]:
    """The labelled controllers run on ``scenario``: the paper's, the optimal-control peers, plus the baselines
    on design-vehicle roads."""
    entries = PAPER_ENTRIES + OPTIMAL_CONTROL_ENTRIES
    if settings.baselines and scenario.vehicle == scenario.design_vehicle:
        entries += tuple(e for e in CLASSICAL_FAMILY if e.runs_on(scenario.design_vehicle))
    return entries


def _controllers(scenario: Scenario, damper: Any, record: Any, nominal_plant: Any,
                 entries: tuple[ControllerEntry, ...] = PAPER_ENTRIES, gains: Mapping[str, Any] | None = None,
                 fair_records: Mapping[str, Any] | None = None) -> dict[str, Any]:
    import controllers
    from controllers.hinf import HinfDirect, HinfModelFollowing
    from experiments.baselines import build_entry

    plant = scenario.plant
    built = {}
    for entry in entries:
        if entry.name == "hinf" and entry.design is None:
            if entry.params.get("scheme") == "direct":
                built[entry.label] = HinfDirect(plant, damper, record)
            else:
                built[entry.label] = HinfModelFollowing(plant, damper, record, model_plant=nominal_plant)
        elif entry.design is not None or entry.tuned is not None:
            built[entry.label] = build_entry(entry, plant, damper, scenario.design_vehicle, gains or {},
                                             fair_records or {})
        else:
            built[entry.label] = controllers.build(entry.name, dict(entry.params), plant, damper)
    return built


def _tuned_controllers(scenario: Scenario, damper: Any, nominal_plant: Any,
                       tuned_records: Mapping[str, Any]) -> dict[str, Any]:
    """The shipped tuned H-infinity designs of this scenario's vehicle, each in its scheme (:data:`TUNED_DESIGNS`)."""
    from controllers.hinf import HinfDirect, HinfModelFollowing

    built = {}
    for label, tuned in tuned_records.items():
        if TUNED_DESIGNS[label][2] == "direct":
            built[label] = HinfDirect(scenario.plant, damper, tuned)
        else:
            built[label] = HinfModelFollowing(scenario.plant, damper, tuned, model_plant=nominal_plant)
    return built


def inertia_band_robustness(weights_path: Any, record: Any) -> dict[str, Any]:
    """The certified closed-loop H-infinity norm of the 6-axle K over the pitch/roll inertia band.

    `synthesis.analyze_points` on the weights file's generalized plant at the
    nominal inertias, the band's two ends (as the simulated scenarios) and its two
    mixed corners, with K (``record``, designed at the nominal inertias) fixed.
    Plain data (it goes into ``config.json`` and the report).
    """
    import control

    from plants import (PAPER_PITCH_INERTIA, PAPER_PITCH_INERTIA_BAND, PAPER_ROLL_INERTIA,
                        PAPER_ROLL_INERTIA_BAND)
    from synthesis import analyze_points
    from synthesis.design import load_design

    pitch, roll = PAPER_PITCH_INERTIA_BAND, PAPER_ROLL_INERTIA_BAND
    points = {"nominal": (PAPER_PITCH_INERTIA, PAPER_ROLL_INERTIA), "low end": (pitch[0], roll[0]),
              "high end": (pitch[1], roll[1]), "low pitch, high roll": (pitch[0], roll[1]),
              "high pitch, low roll": (pitch[1], roll[0])}
    K = control.ss(record.A, record.B, record.C, record.D)
    analysis = analyze_points(load_design(weights_path), K,
                              {label: {"pitch_inertia": p, "roll_inertia": r} for label, (p, r) in points.items()})
    members = {m.label: {"pitch_inertia": points[m.label][0], "roll_inertia": points[m.label][1],
                         "stable": m.stable, "norm": m.norm, "stability_margin": m.stability_margin}
               for m in analysis.members}
    return {"members": members, "worst": analysis.worst.label, "worst_norm": analysis.worst.norm,
            "nominal_norm": members["nominal"]["norm"], "all_stable": analysis.all_stable,
            "design_gamma": record.gamma}


def _add_robustness_section(report: Any, robustness: Mapping[str, Any]) -> None:
    """The report's section of `inertia_band_robustness`."""
    section = report.section("Robustness of the 6-axle H∞ controller over the inertia band")
    norms = [m["norm"] for m in robustness["members"].values()]
    spread = (" The norms agree to 1e-9: the channel that sets the worst-case gain does not involve the "
              "body inertias." if max(norms) <= min(norms) * (1 + 1e-9) else "")
    section.paragraph(
        "The shipped 6-axle K (designed at the nominal inertias) closed around the weights file's generalized "
        "plant at other pitch/roll inertias (`synthesis.analyze_points`: stability and the certified closed-loop "
        f"H∞ norm, AB13DD and the own Hamiltonian bisection agreeing). Design level γ = "
        f"{robustness['design_gamma']:.4g}; worst member: {robustness['worst']} "
        f"(‖T‖∞ = {robustness['worst_norm']:.4g}, {robustness['worst_norm'] / robustness['nominal_norm'] - 1:+.1%} "
        f"against the nominal {robustness['nominal_norm']:.4g}); every loop stable: "
        f"{'yes' if robustness['all_stable'] else 'NO'}." + spread)
    rows = [(label, f"{m['pitch_inertia']:.3g}", f"{m['roll_inertia']:.3g}", "yes" if m["stable"] else "NO",
             f"{m['norm']:.4g}", f"{m['stability_margin']:.3g}") for label, m in robustness["members"].items()]
    section.table(("member", "pitch inertia [kg m²]", "roll inertia [kg m²]", "stable", "‖T‖∞",
                   "stability margin [1/s]"), rows)


def tuned_claims(metrics: Mapping[str, Mapping[str, float]], vehicle: str, road: str) -> tuple[ClaimVerdict, ...]:
    """The paper's claims checked with the tuned H-infinity in the paper's scheme in the place of the shipped one.

    The tuned design is the vehicle's model-following entry of
    :data:`TUNED_DESIGNS`; empty when it was not simulated.
    """
    sets = tuned_claim_sets(metrics, vehicle, road)
    return next((verdicts for label, verdicts in sets.items() if TUNED_DESIGNS[label][2] == "model_following"), ())


def tuned_claim_sets(metrics: Mapping[str, Mapping[str, float]], vehicle: str,
                     road: str) -> dict[str, tuple[ClaimVerdict, ...]]:
    """The paper's claims checked with each tuned H-infinity design in turn in the place of the shipped one.

    Returns
    -------
    dict
        results.json label of every simulated tuned design of ``vehicle``
        (:data:`TUNED_DESIGNS` entries with "tuned" in the label, in that
        order: the paper's scheme first) -> the claims' verdicts with that
        design's metrics as H-infinity's. Which scheme reaches the paper's
        numbers is the question issue 8 asks, so every tuned design gets its
        own verdicts, not only the paper-scheme one.
    """
    labels = [label for label, (owner, _, scheme) in TUNED_DESIGNS.items()
              if owner == vehicle and label in metrics and "tuned" in label]
    labels.sort(key=lambda label: TUNED_DESIGNS[label][2] != "model_following")  # stable: the paper's scheme first
    sets = {}
    for label in labels:
        swapped = {other: values for other, values in metrics.items() if other != "Hinf"}
        swapped["Hinf"] = metrics[label]
        sets[label] = tuple(evaluate_claims(swapped, vehicle, road))
    return sets


def _law_key(controller: Any) -> Any:
    """Identity of a non-H-infinity law (its compiled structure and parameter values); None for H-infinity."""
    if controller.command != "damping":
        return None
    if type(controller).__name__ == "HybridSkyhookGroundhook" and np.all(controller.alpha == 1.0):
        # alpha = 1 is the continuous skyhook with c_sky = gain (controllers.skyhook): the same law
        return ("skyhook_continuous", controller.gain.tobytes(), repr(controller.continuous and
                                                                       controller.continuous.key()))
    if type(controller).__name__ == "ContinuousSkyhook":
        return ("skyhook_continuous", controller.c_sky.tobytes(), repr(controller.continuous and
                                                                        controller.continuous.key()))
    values = tuple((k, np.asarray(v).tobytes()) for k, v in sorted(controller.parameters().items()))
    return (repr(controller.structure_key()), values)


def _saturation(result: Any) -> float:
    damper = result.case.damper
    c = np.asarray(result.damping)
    return float(np.mean((c <= damper.c_min) | (c >= damper.c_max)))


def _model_loop_poles(controller: Any) -> tuple[float, float]:
    poles = np.linalg.eigvals(np.asarray(controller.closed_loop.A, dtype=float))
    return float(-np.max(poles.real)), float(np.max(np.abs(poles)))


def reproduce(settings: ReproduceSettings | None = None, *, log: Callable[[str], None] | None = None,
              figures: bool = True) -> ReproduceOutput:
    """Run the whole job in memory (synthesis, simulations, metrics, claims, figures, reports).

    Parameters
    ----------
    settings : ReproduceSettings, optional
        Default :meth:`ReproduceSettings.create`.
    log : callable, optional
        Receives one progress line per step.
    figures : bool
        Render the PNG figures (the reports reference them).

    Raises
    ------
    ValueError
        A case the harness rejects or a metric that cannot be computed, naming the run.
    synthesis.SynthesisError
        A synthesis or certificate failure.
    """
    from experiments.cache import ControllerCache
    from experiments.plausibility import controller_flags, run_flags
    from experiments.harness import SimulationCase, simulate
    from experiments.metrics import ride_metrics
    from experiments.plots import LabeledResult, comparison_figures, png_bytes
    from experiments.reproduce_report import build_report, frequency_curves, road_figure
    from plants import MultiAxleVehicle, QuarterCar
    from plants.damper import SemiActiveDamper

    settings = settings or ReproduceSettings.create()
    settings.validate()
    say = log or (lambda message: None)
    start = time.perf_counter()
    timings: dict[str, float] = {}
    damper = SemiActiveDamper.paper()
    nominal = {"quarter_car": QuarterCar.paper(), "six_axle": MultiAxleVehicle.paper_six_axle()}

    # 1. H-infinity controllers (cache by weights hash)
    phase = time.perf_counter()
    cache = ControllerCache(settings.cache_dir, enabled=settings.use_cache)
    cached = {}
    for vehicle in settings.designs:
        path = settings.designs[vehicle]
        entry = cache.get(path, log=say)
        say(f"H-infinity {vehicle}: {'cache hit' if entry.hit else 'synthesized'} in {entry.seconds:.1f} s, "
            f"gamma {entry.record.gamma:.4g}, certified norm {entry.record.certified_norm:.4g}, "
            f"order {entry.record.nstates}")
        cached[vehicle] = entry
    fair: dict[str, dict[str, Any]] = {}  # vehicle -> fair-design key -> cache entry
    gains: dict[str, Any] = {}
    if settings.baselines:
        from experiments.baseline_tuning import load_gains
        from synthesis.design import shipped_design

        gains = load_gains()
        for vehicle in settings.designs:
            for key, name in FAIR_DESIGNS.get(vehicle, {}).items():
                entry = cache.get(settings.fair_designs.get(name) or shipped_design(name), log=say)
                say(f"H-infinity {vehicle} fair design {name}: {'cache hit' if entry.hit else 'synthesized'} in "
                    f"{entry.seconds:.1f} s, gamma {entry.record.gamma:.4g}, order {entry.record.nstates}")
                fair.setdefault(vehicle, {})[key] = entry
    cached_tuned = {}
    for label, path in settings.tuned_designs.items():
        entry = cache.get(path, log=say)
        say(f"H-infinity {label}: {'cache hit' if entry.hit else 'synthesized'} in {entry.seconds:.1f} s, "
            f"gamma {entry.record.gamma:.4g}, certified norm {entry.record.certified_norm:.4g}")
        cached_tuned[label] = entry
    timings["controllers"] = time.perf_counter() - phase

    # 2. simulations, metrics, figures, per scenario
    runs: list[RunRecord] = []
    outcomes: list[ScenarioOutcome] = []
    files: dict[str, bytes] = {}
    infos: dict[str, ControllerInfo] = {}
    simulate_seconds = figure_seconds = bound_seconds = 0.0
    bounds: list[Any] = []
    all_scenarios = scenarios(settings)
    flags: list[str] = []  # plausibility flags (experiments.plausibility)
    labels: dict[str, str] = {}
    classical: list[str] = []
    entries_used: dict[str, dict[str, Any]] = {}
    for index, scenario in enumerate(all_scenarios, start=1):
        record = cached[scenario.design_vehicle].record
        entries = controller_entries(settings, scenario)
        fair_records = {key: e.record for key, e in fair.get(scenario.design_vehicle, {}).items()}
        built = _controllers(scenario, damper, record, nominal[scenario.design_vehicle], entries, gains, fair_records)
        flags += controller_flags(built["Hinf"], damper, f"H-infinity {scenario.design_vehicle} on {scenario.vehicle}")
        tuned = {label: e.record for label, e in cached_tuned.items() if TUNED_DESIGNS[label][0] == scenario.design_vehicle}
        built.update(_tuned_controllers(scenario, damper, nominal[scenario.design_vehicle], tuned))
        for label in tuned:
            labels.setdefault(label, CONTROLLER_DISPLAY.get(label, label))
            entries_used.setdefault(label, {})[scenario.design_vehicle] = {
                "name": "hinf", "params": {"scheme": TUNED_DESIGNS[label][2], "discretize": None},
                "weights": str(settings.tuned_designs[label])}
        for entry in entries:
            labels.setdefault(entry.label, entry.display)
            if entry.classical and entry.causal and entry.label not in classical:
                classical.append(entry.label)
            described = {"name": entry.name, "params": entry.resolved_params(scenario.design_vehicle, gains)}
            if entry.design is not None:
                name = FAIR_DESIGNS[scenario.design_vehicle][entry.design]
                described["weights"] = str(settings.fair_designs.get(name, name))
            entries_used.setdefault(entry.label, {})[scenario.design_vehicle] = described
        if scenario.design_vehicle not in infos:
            margin, fastest = _model_loop_poles(built["Hinf"])
            entry = cached[scenario.design_vehicle]
            infos[scenario.design_vehicle] = ControllerInfo(
                vehicle=scenario.design_vehicle, weights_path=str(entry.weights_path),
                weights_sha256=entry.weights_sha256, cache_hit=entry.hit, seconds=entry.seconds,
                cache_entry=None if entry.entry is None else str(entry.entry), summary=dict(entry.summary),
                model_loop_margin=margin, model_loop_fastest=fastest,
                c_nom=tuple(float(c) for c in built["Hinf"].nominal_damping),
                weights_text=record.weights_text or "")
        cases = []
        # entries whose resolved law is the same (e.g. a tuned hybrid whose best alpha is 1 and a tuned
        # continuous skyhook, on the 6-axle vehicle also c_sky = c_max) are simulated once
        same_as: dict[str, int] = {}
        unique: dict[Any, int] = {}
        for label, controller in built.items():
            key = _law_key(controller)
            if key is not None and key in unique:
                same_as[label] = unique[key]
                continue
            try:
                cases.append(SimulationCase(scenario.plant, damper, controller, scenario.road,
                                            duration=settings.duration, dt=settings.dt,
                                            controller_dt=settings.controller_dt,
                                            name=f"{scenario.vehicle}/{scenario.road_name}/{label}"))
            except ValueError as error:
                raise ValueError(f"run {scenario.vehicle}/{scenario.road_name}/{label}: {error}") from None
            same_as[label] = len(cases) - 1
            if key is not None:
                unique[key] = len(cases) - 1
        phase = time.perf_counter()
        simulated = simulate(cases, engine=settings.engine)
        results = [simulated[same_as[label]] for label in built]
        metrics: dict[str, dict[str, float]] = {}
        saturation: dict[str, float] = {}
        for label, result in zip(built, results, strict=True):
            try:
                metrics[label] = ride_metrics(result)
            except ValueError as error:
                raise ValueError(f"run {scenario.vehicle}/{scenario.road_name}/{label}: {error}") from None
            saturation[label] = _saturation(result)
            parameters = {"paper_table": scenario.paper_table} if scenario.paper_table else {}
            if label.startswith("Hinf"):
                if label in cached_tuned:
                    source = cached_tuned[label]
                else:
                    design = next(e.design for e in entries if e.label == label)
                    source = cached[scenario.design_vehicle] if design is None else fair[scenario.design_vehicle][design]
                parameters["weights_sha256"] = source.weights_sha256
                parameters["scheme"] = built[label].scheme
            runs.append(RunRecord(vehicle=scenario.vehicle, controller=label, road=scenario.road_name,
                                  metrics=metrics[label], parameters=parameters))
        simulate_seconds += time.perf_counter() - phase
        say(f"[{index}/{len(all_scenarios)}] {scenario.vehicle} on {scenario.road_name}: "
            f"{len(cases)} controllers in {time.perf_counter() - phase:.1f} s ("
            + ", ".join(f"{_name(k)} {v['rms_accel']:.3g}" for k, v in metrics.items()) + " m/s^2 RMS)")
        if settings.bound and scenario.vehicle == scenario.design_vehicle and (  # issue 9: what is achievable
                not settings.bound_vehicles or scenario.vehicle in settings.bound_vehicles):
            from experiments.bound.reproduce_section import scenario_bound

            phase = time.perf_counter()
            bounds.append(scenario_bound(scenario.vehicle, scenario.road_name, scenario.plant, damper, scenario.road,
                                         built, metrics, settings, say))
            for label, values in bounds[-1].metrics.items():
                if label not in metrics:  # rows simulated only by the bound (the preview MPC)
                    metrics[label] = values
                    runs.append(RunRecord(vehicle=scenario.vehicle, controller=label, road=scenario.road_name,
                                          metrics=values, parameters={}))
            bound_seconds += time.perf_counter() - phase
        figure_paths: dict[str, str] = {}
        if figures and scenario.vehicle == scenario.design_vehicle:  # the band runs are tabulated only
            phase = time.perf_counter()
            drawn = {e.label for e in entries if e.figure}
            labeled = [LabeledResult(labels[label], result) for label, result in zip(built, results) if label in drawn]
            title = f"{scenario.vehicle} on {scenario.road_name}"
            rendered = dict(comparison_figures(labeled, title=title))
            rendered["road"] = road_figure(results[0], title=f"{title}: road under the front wheels")
            for figure_name, figure in rendered.items():
                relative = f"figures/{scenario.vehicle}__{scenario.road_name}__{figure_name}.png"
                files[relative] = png_bytes(figure)
                figure_paths[figure_name] = relative
            figure_seconds += time.perf_counter() - phase
        curves = ()
        if figures and scenario.paper_table:  # the linear loops behind the laws, for the report
            curves = frequency_curves(scenario, built, results, CONTROLLER_DISPLAY, damper)
        verdicts = evaluate_claims(metrics, scenario.design_vehicle, scenario.road_name)
        information = {label: controller.information() for label, controller in built.items()}
        reference = ()
        if settings.baselines and scenario.vehicle == scenario.design_vehicle:  # the baselines ran here
            from experiments.baselines import evaluate_against_best_causal
            from experiments.claims import PAPER_CONTROLLERS

            reference = tuple(evaluate_against_best_causal(
                metrics, CLAIMS, scenario.design_vehicle, scenario.road_name,
                [e.label for e in entries if e.classical and e.causal], PAPER_CONTROLLERS,
                display=lambda label: labels.get(label, label)))
        outcomes.append(ScenarioOutcome(scenario, metrics, figure_paths, saturation, tuple(verdicts), curves,
                                        information=information, reference_verdicts=reference,
                                        tuned_verdicts=tuned_claim_sets(metrics, scenario.design_vehicle,
                                                                        scenario.road_name)))
        del results
    timings["simulations"] = simulate_seconds
    timings["figures"] = figure_seconds
    if settings.bound:
        timings["bound"] = bound_seconds
    robustness: dict[str, Any] = {}
    if settings.inertia_band and "six_axle" in cached:
        phase = time.perf_counter()
        robustness = inertia_band_robustness(settings.designs["six_axle"], cached["six_axle"].record)
        timings["inertia_band_analysis"] = time.perf_counter() - phase
        say(f"inertia band: certified closed-loop norm of the 6-axle K up to {robustness['worst_norm']:.4g} "
            f"({robustness['worst']}), nominal {robustness['nominal_norm']:.4g}")

    config = {
        "command": "semiactive reproduce" + (" --quick" if settings.quick else ""),
        "settings": settings.to_json(),
        "damper": _describe(damper),
        "vehicles": {s.vehicle: _describe(s.plant) for s in all_scenarios},
        "roads": {f"{s.vehicle}/{s.road_name}": _describe(s.road) for s in all_scenarios},
        "controllers": entries_used,
        "designs": {vehicle: {"weights": str(e.weights_path), "sha256": e.weights_sha256, "cache_hit": e.hit,
                              "cache_entry": None if e.entry is None else str(e.entry)}
                    for vehicle, e in cached.items()},
        "fair_designs": {vehicle: {key: {"weights": str(e.weights_path), "sha256": e.weights_sha256,
                                         "cache_hit": e.hit} for key, e in designs.items()}
                         for vehicle, designs in fair.items()},
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
    }
    if robustness:
        config["inertia_band_robustness"] = robustness
    flags += [flag for run in runs for flag in run_flags(run)]
    results = make_results("reproduce_quick" if settings.quick else "reproduce", runs, config,
                           warnings=dict.fromkeys(flags))
    timings["total_before_report"] = time.perf_counter() - start
    output = ReproduceOutput(settings=settings, outcomes=tuple(outcomes), controllers=infos, results=results,
                             config=config, files=files, timings=timings, labels=labels,
                             classical_labels=tuple(classical), robustness=robustness)
    phase = time.perf_counter()
    report = build_report(output)
    if bounds:  # issue 9: the bound's section, added to the report
        from experiments.bound.reproduce_section import add_report_section

        add_report_section(report, bounds)
    if robustness:  # issue 10: the certified H-inf norm of the 6-axle K over the inertia band
        _add_robustness_section(report, robustness)
    if results.warnings:  # physically doubtful input (a custom --design): say so in the report too
        report.section("Plausibility flags").bullets(results.warnings)
    files.update(report.files())  # report.md, report.html and the report's own figures
    files["results.json"] = results_json(results).encode("utf-8")
    files["config.json"] = (json.dumps({"config": config, "versions": dict(results.versions),
                                        "timings_seconds": timings}, indent=2, allow_nan=False) + "\n").encode()
    timings["report"] = time.perf_counter() - phase
    timings["total"] = time.perf_counter() - start
    say(f"done in {timings['total']:.1f} s")
    return output
