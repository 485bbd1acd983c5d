"""The paper's numbers and claims, as data, and the rule that checks a claim against simulated numbers.

Both :mod:`experiments.reproduce` (which evaluates the claims on every road)
and :mod:`experiments.report` (which prints the paper's tables beside the
measured ones) read this module; neither imports the other for it.

* :data:`PAPER_TABLES`: the paper's Tables 1 and 2.
* :data:`CLAIMS`: every claim of the paper that a simulation can check
  (rankings, the H-infinity vs PDD improvements, chattering).
* :func:`evaluate_claims`: verdicts computed from the numbers only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = ["CLAIMS", "CONTROLLER_DISPLAY", "DIRECTION_ONLY", "DOES_NOT_HOLD", "HOLDS", "PAPER_CONTROLLERS",
           "PAPER_METRICS", "PAPER_TABLES", "ClaimVerdict", "PaperClaim", "controller_name", "evaluate_claims",
           "paper_improvement"]

# ----------------------------------------------------------------------------- the paper
#: The paper's Tables 1 and 2: controller -> (RMS body acceleration [m/s^2], absorbed power [W]).
PAPER_TABLES: dict[str, dict[str, tuple[float, float]]] = {
    "quarter_car": {"ADD": (3.764, 8.2293), "PDD": (3.3885, 5.6376), "Hinf": (3.0487, 4.3078),
                    "Passive": (5.5165, 10.4842)},
    "six_axle": {"ADD": (1.1208, 1.0701), "PDD": (0.8836, 0.5585), "Hinf": (0.8319, 0.4841),
                 "Passive": (0.9212, 0.8246)},
}
#: Paper metric columns -> our metric names.
PAPER_METRICS = {"rms_accel": 0, "absorbed_power_paper": 1}

#: Controller labels in results.json -> names printed in tables and legends.
CONTROLLER_DISPLAY = {"Passive": "Passive", "ADD": "ADD", "PDD": "PDD", "Hinf": "H∞",
                      "Hinf_direct": "H∞ direct (clipped)", "Hinf_tuned": "H∞ (tuned)",
                      "Hinf_direct_tuned": "H∞ direct (tuned)", "Hinf_tuned_six_axle": "H∞ (tuned)",
                      "Hinf_mixed": "H∞ mixed H2/H∞", "Hinf_mixed_tuned": "H2/H∞ direct (tuned)",
                      "Hinf_direct_tuned_six_axle": "H∞ direct (tuned)"}
#: The four controllers of the paper (the claims are about them).
PAPER_CONTROLLERS = ("Passive", "ADD", "PDD", "Hinf")


@dataclass(frozen=True)
class PaperClaim:
    """One claim of the paper that the simulation can check.

    Attributes
    ----------
    key : str
        Identifier.
    vehicle : str
        ``"quarter_car"`` or ``"six_axle"``.
    source : str
        Where the paper says it.
    statement : str
        What the paper says (quoted or closely paraphrased).
    kind : {"improvement", "best", "worst", "better", "order"}
        ``improvement``: ``subject`` is lower than ``others[0]`` in ``metric``
        by at least ``claimed`` (relative); ``best`` / ``worst``: lowest /
        highest of the paper's four controllers; ``better``: lower than each
        of ``others``; ``order``: the four sorted ascending are ``others``.
    metric : str
        Metric name (lower is better).
    subject : str
        Controller label the claim is about (``order``: unused).
    others : tuple of str
    claimed : float or None
        Claimed relative improvement (``improvement`` only), as the text rounds it.
    """

    key: str
    vehicle: str
    source: str
    statement: str
    kind: str
    metric: str
    subject: str = ""
    others: tuple[str, ...] = ()
    claimed: float | None = None


def paper_improvement(vehicle: str, metric: str) -> float:
    """1 - H-inf / PDD of the paper's table (the figure behind the text's rounded claim)."""
    column = PAPER_METRICS[metric]
    table = PAPER_TABLES[vehicle]
    return 1.0 - table["Hinf"][column] / table["PDD"][column]


_RMS, _AP, _SW = "rms_accel", "absorbed_power_paper", "switches_per_s"

#: Every checked claim (DESIGN.md §2, paper §IV-V).
CLAIMS: tuple[PaperClaim, ...] = (
    PaperClaim("qc_hinf_best_rms", "quarter_car", "§IV.A, Table 1",
               "H∞ is by far the best approach (lowest RMS sprung acceleration)", "best", _RMS, "Hinf"),
    PaperClaim("qc_hinf_best_ap", "quarter_car", "§IV.A, Fig. 8, Table 1",
               "H∞ has the lowest absorbed power", "best", _AP, "Hinf"),
    PaperClaim("qc_hinf_pdd_rms", "quarter_car", "§IV.A, §V",
               "H∞ improves RMS sprung acceleration by 10 % over PDD", "improvement", _RMS, "Hinf", ("PDD",), 0.10),
    PaperClaim("qc_hinf_pdd_ap", "quarter_car", "§IV.A, §V",
               "H∞ improves absorbed power by 23 % over PDD", "improvement", _AP, "Hinf", ("PDD",), 0.23),
    PaperClaim("qc_pdd_second_rms", "quarter_car", "§IV.A, §V",
               "PDD is the second best method; ADD has worse RMS acceleration than PDD", "better", _RMS, "PDD",
               ("ADD", "Passive")),
    PaperClaim("qc_pdd_second_ap", "quarter_car", "§IV.A, Fig. 8",
               "PDD settles to a lower absorbed power than ADD (and passive)", "better", _AP, "PDD",
               ("ADD", "Passive")),
    PaperClaim("qc_passive_worst_rms", "quarter_car", "§IV.A, Fig. 7",
               "Passive has the highest acceleration", "worst", _RMS, "Passive"),
    PaperClaim("qc_passive_worst_ap", "quarter_car", "§IV.A, Fig. 8",
               "Passive builds up the highest absorbed power", "worst", _AP, "Passive"),
    PaperClaim("qc_order_rms", "quarter_car", "Table 1",
               "RMS ranking H∞ < PDD < ADD < Passive", "order", _RMS, others=("Hinf", "PDD", "ADD", "Passive")),
    PaperClaim("qc_order_ap", "quarter_car", "Table 1",
               "Absorbed-power ranking H∞ < PDD < ADD < Passive", "order", _AP,
               others=("Hinf", "PDD", "ADD", "Passive")),
    PaperClaim("qc_pdd_less_chattering", "quarter_car", "§III.B, §V",
               "PDD chatters less than ADD (damping switches per second)", "better", _SW, "PDD", ("ADD",)),
    PaperClaim("sa_hinf_best_rms", "six_axle", "§IV.B, Table 2",
               "H∞ has the lowest RMS CG acceleration", "best", _RMS, "Hinf"),
    PaperClaim("sa_hinf_best_ap", "six_axle", "§IV.B, Fig. 12",
               "H∞ has the best absorbed power", "best", _AP, "Hinf"),
    PaperClaim("sa_hinf_pdd_rms", "six_axle", "§IV.B, §V",
               "H∞ improves RMS CG acceleration by 6 % over PDD", "improvement", _RMS, "Hinf", ("PDD",), 0.06),
    PaperClaim("sa_hinf_pdd_ap", "six_axle", "§IV.B, §V",
               "H∞ improves absorbed power by 13 % over PDD", "improvement", _AP, "Hinf", ("PDD",), 0.13),
    PaperClaim("sa_add_worst_rms", "six_axle", "§IV.B, §V",
               "ADD has the lowest performance, even below passive (RMS)", "worst", _RMS, "ADD"),
    PaperClaim("sa_add_worst_ap", "six_axle", "§IV.B, Fig. 12",
               "ADD builds up the highest absorbed power; passive is better than ADD", "worst", _AP, "ADD"),
    PaperClaim("sa_pdd_beats_rms", "six_axle", "§IV.B, §V",
               "PDD performs better than ADD and passive (RMS)", "better", _RMS, "PDD", ("ADD", "Passive")),
    PaperClaim("sa_pdd_beats_ap", "six_axle", "§IV.B, §V",
               "PDD performs better than ADD and passive (absorbed power)", "better", _AP, "PDD",
               ("ADD", "Passive")),
    PaperClaim("sa_order_rms", "six_axle", "Table 2",
               "RMS ranking H∞ < PDD < Passive < ADD", "order", _RMS, others=("Hinf", "PDD", "Passive", "ADD")),
    PaperClaim("sa_order_ap", "six_axle", "Table 2",
               "Absorbed-power ranking H∞ < PDD < Passive < ADD", "order", _AP,
               others=("Hinf", "PDD", "Passive", "ADD")),
)

#: Verdict words.
HOLDS, DIRECTION_ONLY, DOES_NOT_HOLD = "holds", "direction only", "does not hold"


@dataclass(frozen=True)
class ClaimVerdict:
    """A claim checked on one road.

    Attributes
    ----------
    claim : PaperClaim
    road : str
    verdict : {"holds", "direction only", "does not hold"}
        ``direction only``: an improvement claim whose sign holds but whose
        size is below the claimed one (less half a percentage point, the
        text's rounding).
    measured : float or None
        The measured relative improvement (``improvement`` claims).
    explanation : str
        The numbers behind the verdict.
    """

    claim: PaperClaim
    road: str
    verdict: str
    measured: float | None
    explanation: str


def controller_name(label: str) -> str:
    """The display name of a results.json controller label (:data:`CONTROLLER_DISPLAY`, else the label)."""
    return CONTROLLER_DISPLAY.get(label, label)


def evaluate_claims(metrics: Mapping[str, Mapping[str, float]], vehicle: str, road: str,
                    claims: Sequence[PaperClaim] = CLAIMS) -> list[ClaimVerdict]:
    """Check the claims about ``vehicle`` against ``metrics[controller][metric]`` of one road.

    Verdicts are computed from the numbers only: ``best``/``worst``/``better``/
    ``order`` hold iff the strict inequalities hold; an ``improvement`` of
    ``claimed`` holds iff the measured ``1 - subject / other`` is at least
    ``claimed - 0.005`` (the text rounds to whole percent), is ``direction
    only`` iff it is positive but smaller, and does not hold otherwise.
    """
    verdicts = []
    for claim in claims:
        if claim.vehicle != vehicle:
            continue
        unit = _unit(claim.metric)
        value = {label: metrics[label][claim.metric] for label in PAPER_CONTROLLERS
                 if label in metrics and claim.metric in metrics[label]}
        measured = None
        if claim.kind == "improvement":
            subject, other = value[claim.subject], value[claim.others[0]]
            measured = 1.0 - subject / other
            if measured >= claim.claimed - 0.005:
                verdict = HOLDS
            elif measured > 0:
                verdict = DIRECTION_ONLY
            else:
                verdict = DOES_NOT_HOLD
            change = "lower" if measured > 0 else "higher"
            explanation = (f"{controller_name(claim.subject)} {subject:.4g} vs {controller_name(claim.others[0])} {other:.4g} {unit}: "
                           f"{abs(measured) * 100:.1f} % {change} (claimed {claim.claimed * 100:.0f} % lower)")
        elif claim.kind in ("best", "worst"):
            ordered = sorted(value, key=value.get, reverse=claim.kind == "worst")
            verdict = HOLDS if ordered[0] == claim.subject and value[ordered[0]] != value[ordered[1]] \
                else DOES_NOT_HOLD
            word = "lowest" if claim.kind == "best" else "highest"
            explanation = (f"{word}: {controller_name(ordered[0])} {value[ordered[0]]:.4g} {unit}; "
                           + ", ".join(f"{controller_name(k)} {value[k]:.4g}" for k in ordered[1:]))
        elif claim.kind == "better":
            losers = [other for other in claim.others if not value[claim.subject] < value[other]]
            verdict = HOLDS if not losers else DOES_NOT_HOLD
            explanation = (f"{controller_name(claim.subject)} {value[claim.subject]:.4g} {unit} vs "
                           + ", ".join(f"{controller_name(o)} {value[o]:.4g}" for o in claim.others)
                           + ("" if not losers else f" (not lower than {', '.join(map(controller_name, losers))})"))
        elif claim.kind == "order":
            ordered = sorted(value, key=value.get)
            distinct = len(set(value.values())) == len(value)
            verdict = HOLDS if tuple(ordered) == tuple(claim.others) and distinct else DOES_NOT_HOLD
            explanation = "measured " + " < ".join(f"{controller_name(k)} {value[k]:.4g}" for k in ordered) + f" {unit}"
        else:  # pragma: no cover - the claim table is fixed
            raise ValueError(f"unknown claim kind {claim.kind!r}")
        verdicts.append(ClaimVerdict(claim, road, verdict, measured, explanation))
    return verdicts


def _unit(metric: str) -> str:
    from experiments.metrics import METRIC_UNITS

    return METRIC_UNITS.get(metric, "")
