"""Robustness of one controller over a set of plants: `analyze` and `analyze_design`.

`analyze` closes ``u = K y`` around every generalized plant of a list (or a
mapping label -> plant) and reports, for each member, whether the loop is
stable and its H-infinity norm, computed independently of any synthesis
(`synthesis.certificate.certify_closed_loop`: slycot AB13DD on the real Schur
form and the own Hamiltonian bisection, which must agree), plus the worst
member. `analyze_design` builds the members from a weights file by overriding
one plant parameter over a grid (an inertia band, a payload range, a tyre
stiffness), keeping the weights, so that the norms are comparable with the
design's own.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from .certificate import Certificate, certify_closed_loop, single_blas_thread
from .checks import partition_plant

__all__ = ["AnalysisMember", "RobustnessAnalysis", "analyze", "analyze_design", "analyze_points"]


@dataclass(frozen=True)
class AnalysisMember:
    """One plant of the set.

    Attributes
    ----------
    label : str
    stable : bool
        The closed loop is stable.
    norm : float
        Certified H-infinity norm of the closed loop w -> z (``inf`` if unstable).
    certificate : Certificate
        At the member's own norm: ``certified`` means both norm computations agree.
    stability_margin : float
        ``-max Re(eig)`` of the closed loop [1/s].
    """

    label: str
    stable: bool
    norm: float
    certificate: Certificate
    stability_margin: float


@dataclass(frozen=True)
class RobustnessAnalysis:
    """Outcome of `analyze`.

    Attributes
    ----------
    members : tuple of AnalysisMember
        In the order given.
    worst : AnalysisMember
        The member with the largest norm (an unstable one if any).
    all_stable : bool
    """

    members: tuple
    worst: AnalysisMember
    all_stable: bool

    @property
    def norms(self) -> np.ndarray:
        """Norms of the members, shape (n_members,)."""
        return np.array([m.norm for m in self.members])

    def summary(self) -> str:
        lines = [f"{len(self.members)} plants, all stable: {self.all_stable}; worst: {self.worst.label} "
                 f"(||T||inf = {self.worst.norm:.6g})"]
        for m in self.members:
            lines.append(f"  {m.label}: {'stable' if m.stable else 'UNSTABLE'}, ||T||inf = {m.norm:.6g}, "
                         f"margin {m.stability_margin:.4g} 1/s")
        return "\n".join(lines)


@single_blas_thread
def analyze(K, plants, nmeas: int, ncon: int, *, tol: float = 1e-6) -> RobustnessAnalysis:
    """Certified closed-loop H-infinity norms of one controller over several plants.

    Parameters
    ----------
    K : control.StateSpace
        Continuous-time controller, ``nmeas`` inputs, ``ncon`` outputs, ``u = K y``.
    plants : sequence of control.StateSpace, or mapping label -> StateSpace
        Generalized plants with the partition of `synthesis.hinfsyn` (the last
        ``nmeas`` outputs are y, the last ``ncon`` inputs u), all with the same
        signal counts as far as K is concerned.
    nmeas, ncon : int
    tol : float
        Relative agreement required of the two norm computations.

    Returns
    -------
    RobustnessAnalysis

    Raises
    ------
    ValueError
        Empty set, a plant that is not a StateSpace or does not fit K.
    """
    if isinstance(K, control.TransferFunction):
        K = control.ss(K)
    if not isinstance(K, control.StateSpace) or K.dt not in (0, None):
        raise ValueError("K must be a continuous-time control.StateSpace")
    if K.ninputs != nmeas or K.noutputs != ncon:
        raise ValueError(f"K must have nmeas={nmeas} inputs and ncon={ncon} outputs, got "
                         f"{K.ninputs} and {K.noutputs}")
    if isinstance(plants, Mapping):
        items = [(str(label), P) for label, P in plants.items()]
    elif isinstance(plants, Sequence) and not isinstance(plants, (str, bytes)):
        items = [(f"plants[{i}]", P) for i, P in enumerate(plants)]
    else:
        raise ValueError("plants must be a list of StateSpace or a mapping label -> StateSpace")
    if not items:
        raise ValueError("plants is empty")
    members = []
    for label, P in items:
        if isinstance(P, control.TransferFunction):
            P = control.ss(P)
        if not isinstance(P, control.StateSpace):
            raise ValueError(f"{label} must be a control.StateSpace, got {type(P).__name__}")
        try:
            partition_plant(P, nmeas, ncon)
        except ValueError as exc:
            raise ValueError(f"{label}: {exc}") from None
        CL = P.lft(K, ncon, nmeas)
        A = np.asarray(CL.A, dtype=float)
        poles = np.linalg.eigvals(A) if A.size else np.zeros(0)
        margin = float(-poles.real.max()) if poles.size else math.inf
        if not margin > 0:
            cert = certify_closed_loop(CL, 1.0, tol)
            members.append(AnalysisMember(label, False, math.inf, cert, margin))
            continue
        import scipy.linalg as sla

        T, Z = sla.schur(A, output="real")
        norm = float(control.linfnorm(control.ss(T, Z.T @ CL.B, CL.C @ Z, CL.D), tol=1e-10)[0])
        cert = certify_closed_loop(CL, max(norm, 1e-300), tol)
        members.append(AnalysisMember(label, bool(cert.stable), float(max(norm, cert.norm_hamiltonian)),
                                      cert, margin))
    worst = max(members, key=lambda m: m.norm)
    return RobustnessAnalysis(tuple(members), worst, all(m.stable for m in members))


def analyze_design(design, parameter: str, values: Sequence[Any], *, tol: float = 1e-6) -> RobustnessAnalysis:
    """`analyze` a synthesized design's K over a grid of one plant parameter.

    Parameters
    ----------
    design : synthesis.Design
        What `synthesis.synthesize` returned.
    parameter : str
        A field of the design's plant (as in ``plant.parameters`` of a weights file,
        e.g. ``pitch_inertia`` of the 6-axle vehicle, ``sprung_mass`` of the quarter car).
    values : sequence
        Values of the parameter; each member is the weights file's generalized plant
        with ``plant.parameters[parameter] = value`` (labels ``"<parameter>=<value>"``).

    Returns
    -------
    RobustnessAnalysis

    Raises
    ------
    synthesis.DesignFileError
        Unknown parameter or invalid value (the field is named).
    """
    if not isinstance(values, Sequence) or isinstance(values, (str, bytes)) or not values:
        raise ValueError("values must be a non-empty list")
    points = {(f"{parameter}={value:g}" if isinstance(value, (int, float)) else f"{parameter}={value}"):
              {parameter: value} for value in values}
    return analyze_points(design.spec, design.K, points, tol=tol)


def analyze_points(spec, K, points: Mapping[str, Mapping[str, Any]], *, tol: float = 1e-6) -> RobustnessAnalysis:
    """`analyze` one K over plant-parameter points of a weights file.

    Parameters
    ----------
    spec : synthesis.design.DesignSpec
        The weights file K was designed from.
    K : control.StateSpace
        Its controller (inputs the design's measurements, outputs its controls).
    points : mapping label -> mapping parameter -> value
        Each member is the weights file's generalized plant with those
        ``plant.parameters`` overridden (several at once: e.g. pitch and roll inertia).

    Raises
    ------
    ValueError
        No points; synthesis.DesignFileError for an unknown parameter or invalid value.
    """
    from .design import build_generalized_plant, design_from_dict

    if not isinstance(points, Mapping) or not points:
        raise ValueError("points must be a non-empty mapping label -> {parameter: value}")
    base = spec.model_dump(mode="python")
    plants, partition = {}, None
    for label, overrides in points.items():
        if not isinstance(overrides, Mapping):
            raise ValueError(f"points[{label!r}] must be a mapping parameter -> value")
        data = {**base, "plant": {**base["plant"], "parameters": {**base["plant"]["parameters"], **overrides}}}
        member = build_generalized_plant(design_from_dict(data, source=f"analyze_points({label})"))
        plants[str(label)] = member.P
        partition = (member.nmeas, member.ncon)
    return analyze(K, plants, *partition, tol=tol)
