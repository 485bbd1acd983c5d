"""Discrete-time H-infinity design against the Tustin discretization of the continuous K, in the loop.

An ECU runs K at a sample rate. Two ways to get a discrete K from one weights file:

* ``tustin``: the continuous design (`synthesis.design.synthesize`) sampled by the
  bilinear map at the rate (what ``hinf`` with ``discretize: tustin`` does);
* ``dhinfsyn``: the generalized plant sampled by zero-order hold at the rate
  (exact at the sampling instants for a held command) and the H-infinity problem
  solved in discrete time there (`synthesis.discrete.dhinfsyn`, certified in
  discrete time).

`compare_discrete` builds both at each rate, reports the discrete-time norm of each
one's loop with the ZOH-sampled generalized plant (``lft(P_d, K)``; the discrete
design is optimal for exactly this problem up to its back-off, so no discrete K has
a smaller norm than its ``gamma_opt``), and simulates both in the semi-active loop
of the harness (`experiments.harness.simulate`, controller period = 1 / rate) on
one road. ``semiactive bench synth --discrete`` prints the table.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import control
import numpy as np

__all__ = ["DiscreteComparisonRow", "compare_discrete", "format_comparison", "METRICS"]

#: [Hz] where `DiscreteComparisonRow.comfort_gain` evaluates the road -> comfort channel.
COMFORT_FREQUENCIES_HZ = (1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 15.0, 30.0)

#: Metrics printed (`experiments.metrics.ride_metrics` names).
METRICS = ("rms_accel", "absorbed_power", "rms_tire_force_ratio", "max_travel")


@dataclass(frozen=True)
class DiscreteComparisonRow:
    """One discrete controller at one rate.

    Attributes
    ----------
    rate_hz : float
        [Hz] controller sample rate.
    method : {"tustin", "dhinfsyn"}
    discrete_norm : float
        H-infinity norm of ``lft(P_d, K)`` with the ZOH-sampled generalized plant
        (inf if that loop is unstable).
    discrete_gamma_opt : float
        ``gamma_opt`` of the discrete design at this rate (the lower bound of
        ``discrete_norm`` over all discrete controllers).
    fastest_pole_hz : float
        [Hz] of the continuous design's fastest controller pole (Tustin warps
        frequencies near Nyquist = rate / 2); nan for ``dhinfsyn``.
    metrics : dict
        ``ride_metrics`` of the loop on the road.
    comfort_h2 : float
        H2 norm from the first disturbance (the road) to the first performance output (the
        comfort output of the shipped designs) of the energy-sampled loop
        (`synthesis.discrete.sample_generalized_plant` of that output alone): the RMS the
        loop gives that output for a held white road, which H-infinity does not minimize
        (inf if the loop is unstable).
    peak_hz : float
        [Hz] where the sampled loop's H-infinity norm (``discrete_norm``) is reached.
    comfort_gain : dict
        ``{f [Hz]: |T(e^{j 2 pi f Ts})|}`` of that road -> comfort channel at
        `COMFORT_FREQUENCIES_HZ`: where the two controllers differ below the norm.
    synthesis_time : float
        [s] making K (for ``tustin``: sampling only; the continuous design is shared).
    """

    rate_hz: float
    method: str
    discrete_norm: float
    discrete_gamma_opt: float
    fastest_pole_hz: float
    metrics: dict = field(default_factory=dict)
    synthesis_time: float = math.nan
    comfort_h2: float = math.nan
    peak_hz: float = math.nan
    comfort_gain: dict = field(default_factory=dict)


def _rates(rates_hz: Sequence[float]) -> tuple[float, ...]:
    if isinstance(rates_hz, (int, float)):
        rates_hz = (rates_hz,)
    out = []
    for rate in rates_hz:
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rates_hz must be positive numbers [Hz], got {rate!r}")
        out.append(float(rate))
    if not out:
        raise ValueError("rates_hz must name at least one rate")
    return tuple(out)


def _discrete_norm(Pd: control.StateSpace, K: control.StateSpace, nmeas: int, ncon: int) -> float:
    from synthesis.discrete import certify_discrete

    CL = Pd.lft(K, ncon, nmeas)
    return float(certify_discrete(CL, 1.0).norm)


def _comfort(P: control.StateSpace, K: control.StateSpace, nmeas: int, ncon: int) -> tuple[float, dict]:
    """Energy-sampled loop with K, first input -> first performance output: (H2 norm, gains at
    `COMFORT_FREQUENCIES_HZ`)."""
    import scipy.linalg as sla

    from synthesis.discrete import sample_generalized_plant

    nz = P.noutputs - nmeas
    rows = [0] + list(range(nz, P.noutputs))
    single = control.ss(P.A, P.B, np.asarray(P.C)[rows], np.asarray(P.D)[rows])
    Ts = float(K.dt)
    CL = sample_generalized_plant(single, Ts, nmeas, ncon).lft(K, ncon, nmeas)
    channel = CL[:, 0]
    gains = {f: float(np.linalg.norm(channel(np.exp(2j * math.pi * f * Ts)))) for f in COMFORT_FREQUENCIES_HZ
             if f < 0.5 / Ts}
    A, B, C, D = (np.asarray(M, dtype=float) for M in (channel.A, channel.B, channel.C, channel.D))
    if A.size and np.abs(np.linalg.eigvals(A)).max() >= 1.0:
        return math.inf, gains
    W = sla.solve_discrete_lyapunov(A, B @ B.T) if A.size else np.zeros((0, 0))
    return float(math.sqrt(max(np.trace(C @ W @ C.T + D @ D.T), 0.0))), gains


def _peak_hz(Pd: control.StateSpace, K: control.StateSpace, nmeas: int, ncon: int) -> float:
    CL = Pd.lft(K, ncon, nmeas)
    if np.abs(np.linalg.eigvals(np.asarray(CL.A, dtype=float))).max() >= 1.0:
        return math.nan
    return float(control.linfnorm(CL, tol=1e-8)[1]) / (2 * math.pi)


def compare_discrete(design: Any = "quarter_car", rates_hz: Sequence[float] = (1000.0, 200.0), *,
                     road: Any = None, duration: float = 5.0, dt: float = 1e-4,
                     scheme: str = "model_following", engine: str = "casadi",
                     sampling: str = "energy") -> list[DiscreteComparisonRow]:
    """Tustin of the continuous K against the discrete design, at each rate.

    Parameters
    ----------
    design : str or Path
        Weights file or shipped design name (a plant with one damper per corner).
    rates_hz : sequence of float
        [Hz] ECU rates; each must make ``1 / rate`` a whole multiple of ``dt``.
    road : road object, optional
        Default: the paper's Figure 5 stand-in (`plants.roads.paper_figure5_road`).
    duration, dt : float
        [s] simulated time and integration step.
    scheme : {"model_following", "direct"}
        The ``hinf`` scheme (`controllers.hinf`).
    engine : {"casadi", "numpy"}
    sampling : {"energy", "zoh"}
        How the generalized plant is sampled for the discrete design and for the
        ``discrete_norm`` column (`synthesis.discrete.sample_generalized_plant`): the
        performance output's energy over each period (default) or its value at the
        sampling instants (``control.c2d(P, Ts, "zoh")``, which counts the force weight's
        high-frequency gain over whole periods).

    Returns
    -------
    list of DiscreteComparisonRow
        ``tustin`` then ``dhinfsyn`` for each rate, in the order of ``rates_hz``.
    """
    from controllers.hinf import SCHEMES, HinfDirect, HinfModelFollowing, record_from_design
    from experiments.harness import SimulationCase, simulate
    from experiments.metrics import ride_metrics
    from plants.damper import SemiActiveDamper
    from plants.roads import paper_figure5_road
    from synthesis.design import load_design, shipped_design, synthesize
    from synthesis.discrete import SAMPLINGS, dhinfsyn, sample_generalized_plant
    from synthesis.export import ControllerRecord

    rates = _rates(rates_hz)
    for rate in rates:
        if abs(round(1.0 / rate / dt) * dt - 1.0 / rate) > 1e-9 / rate:
            raise ValueError(f"rates_hz: 1/{rate:g} Hz = {1.0 / rate:g} s is not a whole multiple of "
                             f"dt = {dt:g} s")
    if sampling not in SAMPLINGS:
        raise ValueError(f"sampling must be one of {', '.join(SAMPLINGS)}, got {sampling!r}")
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    path = shipped_design(design) if isinstance(design, str) and not design.endswith((".yaml", ".yml")) else design
    spec = load_design(path)
    continuous = synthesize(spec)
    generalized = continuous.generalized_plant
    P, nmeas, ncon = generalized.P, generalized.nmeas, generalized.ncon
    plant = generalized.plant
    damper = SemiActiveDamper.paper()
    road = paper_figure5_road() if road is None else road
    base = record_from_design(continuous)
    poles = np.linalg.eigvals(np.asarray(continuous.K.A, dtype=float))
    fastest_hz = float(np.abs(poles).max() / (2 * math.pi)) if poles.size else 0.0
    solver = {k: v for k, v in dict(spec.solver).items() if k not in ("parallel", "worker_timeout")}

    def loop(record):
        cls = HinfModelFollowing if scheme == "model_following" else HinfDirect
        options = {"model_plant": plant} if scheme == "model_following" else {}
        return cls(plant, damper, record, **options)

    rows, cases = [], []
    for rate in rates:
        Ts = 1.0 / rate
        Pd = sample_generalized_plant(P, Ts, nmeas, ncon, performance=sampling)
        start = time.perf_counter()
        discrete = dhinfsyn(Pd, nmeas, ncon, **solver)
        d_time = time.perf_counter() - start
        start = time.perf_counter()
        Kt = control.c2d(continuous.K, Ts, "tustin")
        Kt = control.ss(Kt.A, Kt.B, Kt.C, Kt.D, Ts, inputs=list(continuous.K.input_labels),
                        outputs=list(continuous.K.output_labels))
        t_time = time.perf_counter() - start
        Kd = control.ss(discrete.K.A, discrete.K.B, discrete.K.C, discrete.K.D, Ts,
                        inputs=list(continuous.K.input_labels), outputs=list(continuous.K.output_labels))
        for method, K, norm, elapsed, pole in (
                ("tustin", Kt, _discrete_norm(Pd, Kt, nmeas, ncon), t_time, fastest_hz),
                ("dhinfsyn", Kd, discrete.certified_norm, d_time, math.nan)):
            record = ControllerRecord.from_statespace(
                K, gamma=discrete.gamma if method == "dhinfsyn" else base.gamma, certified_norm=norm,
                weights_text=base.weights_text, c_nom=base.c_nom, plant_name=base.plant_name,
                method=f"{method} {rate:g} Hz")
            h2, gains = _comfort(P, K, nmeas, ncon)
            rows.append(DiscreteComparisonRow(rate, method, norm, float(discrete.gamma_opt), pole,
                                              synthesis_time=elapsed, comfort_h2=h2,
                                              peak_hz=_peak_hz(Pd, K, nmeas, ncon), comfort_gain=gains))
            cases.append(SimulationCase(plant=plant, damper=damper, controller=loop(record), road=road,
                                        duration=duration, dt=dt, controller_dt=Ts,
                                        name=f"{method}_{rate:g}Hz"))
    results = simulate(cases, engine=engine)
    return [DiscreteComparisonRow(r.rate_hz, r.method, r.discrete_norm, r.discrete_gamma_opt, r.fastest_pole_hz,
                                  ride_metrics(result), r.synthesis_time, r.comfort_h2, r.peak_hz,
                                  r.comfort_gain)
            for r, result in zip(rows, results, strict=True)]


def format_comparison(rows: Sequence[DiscreteComparisonRow], metrics: Sequence[str] = METRICS) -> str:
    """Table: per rate and method the discrete norm and the metrics, and dhinfsyn / tustin - 1."""
    head = f"{'rate [Hz]':>9}  {'method':<9}{'||lft(Pd,K)||':>14}{'gamma_opt_d':>12}{'comfort H2':>12}" + \
        "".join(f"{m:>22}" for m in metrics)
    lines = [head]
    by_rate: dict[float, dict[str, DiscreteComparisonRow]] = {}
    for row in rows:
        by_rate.setdefault(row.rate_hz, {})[row.method] = row
        lines.append(f"{row.rate_hz:>9g}  {row.method:<9}{row.discrete_norm:>14.6g}{row.discrete_gamma_opt:>12.6g}"
                     f"{row.comfort_h2:>12.4g}" + "".join(f"{row.metrics.get(m, math.nan):>22.6g}" for m in metrics))
    for rate, pair in by_rate.items():
        if {"tustin", "dhinfsyn"} <= set(pair):
            t, d = pair["tustin"], pair["dhinfsyn"]
            diffs = "".join(f"{d.metrics.get(m, math.nan) / t.metrics.get(m, math.nan) - 1:>+22.2%}"
                            for m in metrics)
            lines.append(f"{rate:>9g}  {'d/t - 1':<9}{d.discrete_norm / t.discrete_norm - 1:>+14.2%}{'':>12}"
                         f"{d.comfort_h2 / t.comfort_h2 - 1:>+12.2%}" + diffs)
    lines.append("road -> comfort |T| of the energy-sampled loop (the sampled-loop norm is reached at peak):")
    for row in rows:
        lines.append(f"{row.rate_hz:>9g}  {row.method:<9}peak {row.peak_hz:6.2f} Hz; " +
                     ", ".join(f"{f:g} Hz {g:.3g}" for f, g in row.comfort_gain.items()))
    return "\n".join(lines)
