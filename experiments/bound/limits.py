"""The bound's travel and tyre-load limits as linear rows of the state, and their augmented Lagrangian.

The reduced-space solvers (:mod:`experiments.bound.reduced`, :mod:`experiments.bound.ddp`) keep the
limits out of the variables' bounds: a limit row ``g_k = G z_k + h_k`` (``|g_k| <= 1``, at the state
after each sample) enters through the Powell-Hestenes-Rockafellar augmented Lagrangian, with outer
multiplier updates.
"""

from __future__ import annotations

import numpy as np

from experiments.bound.problem import BoundProblem


def limit_rows(problem: BoundProblem, travel_limit: float, sample_road: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(G, h)``: the limit ratios of samples 1..N are ``z_k @ G.T + h[k - 1]``, limits ``|.| <= 1``.

    Parameters
    ----------
    problem : BoundProblem
    travel_limit : float
        ``|x_def|`` bound [m].
    sample_road : ndarray, shape (N + 1, n_corners)
        Road at the sample instants [m] (the tyre load's road term).

    Returns
    -------
    G : ndarray, shape (n_rows, n_z)
        Travel rows (one per corner) and, with a tyre-load limit, tyre-load rows.
    h : ndarray, shape (N, n_rows)
        The rows' road terms at samples 1..N (zero for travel).
    """
    model, N = problem.model, problem.n_samples
    rows = [(model.C_def / travel_limit, np.zeros((N, model.n_corners)))]
    if problem.tire_load_limit is not None:
        denominator = model.static_loads * problem.tire_load_limit
        rows.append((model.C_tire / denominator[:, None], sample_road[1:N + 1] @ model.D_tire.T / denominator[None, :]))
    return np.vstack([G for G, _ in rows]), np.hstack([h for _, h in rows])


def phr_penalty(g: np.ndarray, mu_upper: np.ndarray, mu_lower: np.ndarray, rho: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """PHR terms of the limit ratios ``g`` (N, n_rows) with multipliers ``mu_upper``, ``mu_lower`` (N, n_rows)
    and penalty ``rho``: the value per sample (N,), its derivative and its second derivative in ``g``
    (N, n_rows; the second is ``rho`` where a term is active, else 0)."""
    upper = np.maximum(0.0, mu_upper + rho * (g - 1.0))
    lower = np.maximum(0.0, mu_lower + rho * (-g - 1.0))
    value = ((upper ** 2 - mu_upper ** 2) + (lower ** 2 - mu_lower ** 2)).sum(axis=1) / (2.0 * rho)
    curvature = rho * ((upper > 0) | (lower > 0))
    return value, upper - lower, curvature


def phr_update(g: np.ndarray, mu_upper: np.ndarray, mu_lower: np.ndarray, rho: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """The first-order multiplier update of :func:`phr_penalty` at the limit ratios ``g``."""
    return np.maximum(0.0, mu_upper + rho * (g - 1.0)), np.maximum(0.0, mu_lower + rho * (-g - 1.0))
