"""The semi-active bound's NLP solved by FATROP (structure-exploiting interior point, in CasADi).

The NLP is the one of :func:`experiments.bound.semiactive.solve_nlp` (same
variables, scaling, objective and limits), written in the stage-wise form
FATROP's CasADi interface needs: variables ``x_0, u_0, x_1, u_1, ..., x_N``
(state ``zs_k``, coefficients ``cs_k``: already the layout of
:class:`experiments.bound.sample_functions.NlpFunctions`) and constraints
ordered stage by stage, each gap written ``x_{k+1} - F(x_k, u_k)`` (FATROP
eliminates the dynamics by a Riccati recursion and wants ``+I`` on
``x_{k+1}``), each limit row after the gap that opens its stage.

FATROP's interface takes no user derivative functions: it differentiates
the NLP expression itself. The expression therefore calls one per-sample
function ``map``-ped over the horizon, loaded from a compiled library that
also holds the derivatives CasADi's AD asks for when it differentiates that
call (named by CasADi's convention, :func:`differentiable_sample`): the
Jacobian ``jac_<f>``, the reverse derivative ``adj1_<f>`` (the gradient of
the Lagrangian) and its Jacobian ``jac_adj1_<f>`` (the Hessian). So the
Hessian of the whole horizon is again one compiled per-sample Hessian, mapped
-- but CasADi's AD multiplies each sample's block by its colouring's seed
directions in its virtual machine, which costs 4-6 times the block itself.

A measurement (``semiactive bench bound --levers``), not used by
:func:`experiments.bound.compute.compute_bound`: on the 6-axle it converges to
the same (or a better) local optimum as IPOPT, but needs as many iterations,
each slower, and CasADi 3.8.2's interface setup is quadratic in the samples
(minutes at 1000, tens of minutes at 5000); the numbers are in the README.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from experiments.bound.problem import BoundProblem
from experiments.bound.sample_functions import C_SCALE

#: Default FATROP options (overridable). ``mu_init``: the barrier from 1e-3, as IPOPT's
#: :data:`experiments.bound.semiactive.VEHICLE_IPOPT` (from passive the coefficients sit well inside
#: their box, so a large first barrier only pushes them around).
DEFAULT_FATROP: dict[str, Any] = {"tol": 1e-8, "tol_acceptable": 1e-6, "max_iter": 500, "mu_init": 1e-3,
                                  "print_level": 0}

#: Names of FATROP's return flags (the others are reported by number).
FATROP_STATUS = {0: "Solve_Succeeded", 1: "Maximum_Iterations_Exceeded"}


def differentiable_sample(model: Any, m: int, h: float, c_max: float, *, name: str = "ride") -> Any:
    """The per-sample function ``(zs, cs, P, S, wy) -> (zn, cost)`` with compiled derivatives.

    Returns a CasADi ``external`` (or, without a C compiler or with ``SEMIACTIVE_NO_JIT=1``,
    the SX function itself) whose library also holds ``jac_<f>``, ``adj1_<f>`` and
    ``jac_adj1_<f>``, which CasADi's AD loads by name when it differentiates a call of
    ``<f>`` (forward derivatives through the Jacobian). Derivatives with respect to ``P``,
    ``S`` and ``wy`` are declared structurally zero: the NLP passes them as constants,
    and their blocks would be most of the code.

    Parameters
    ----------
    model : controllers.ride_ocp.RideModel
        The unweighted model (weights ``wy`` are an input).
    m : int
        Harness steps per controller sample.
    h : float
        Harness step [s].
    c_max : float
        Largest coefficient [N s/m] (sets the Taylor order).
    name : str
        Prefix of the function names.
    """
    import casadi as ca

    from experiments.bound.sample_functions import compiled_functions_library, scaled_sample

    (zs, cs, P, S, wy), (zn, cost) = scaled_sample(model, m, h, c_max)
    n_z = model.n_z
    inputs, in_names = [zs, cs, P, S, wy], ["zs", "cs", "P", "S", "wy"]
    outputs, out_names = [zn, cost], ["zn", "cost"]
    fname = f"{name}_fatrop_eval"
    f = ca.Function(fname, inputs, outputs, in_names, out_names)

    def empty_like(e: Any) -> Any:  # a nominal-output input: CasADi passes no values
        return ca.SX(ca.Sparsity(e.size1(), e.size2()))

    def jacobian_function(func_name: str, ins: list, in_nm: list, outs: list, out_nm: list,
                          active: tuple[int, ...]) -> Any:
        """CasADi's Jacobian signature: (inputs, out_<outputs>) -> jac_<o>_<i> for every o, i; the blocks
        of the inputs not in ``active`` are structurally zero."""
        nominal = [empty_like(o) for o in outs]
        blocks, names = [], []
        for o, on in zip(outs, out_nm):
            for j, (i, inm) in enumerate(zip(ins, in_nm)):
                if j in active and o.nnz() > 0:
                    blocks.append(ca.densify(ca.jacobian(ca.vec(o), ca.vec(i))))
                else:
                    blocks.append(ca.SX(ca.Sparsity(o.numel(), i.numel())))
                names.append(f"jac_{on}_{inm}")
        return ca.Function(f"jac_{func_name}", ins + nominal, blocks, in_nm + [f"out_{n}" for n in out_nm], names)

    # reverse derivative with one direction: the Lagrangian's gradient of one sample
    adj_zn, adj_cost = ca.SX.sym("adj_zn", n_z), ca.SX.sym("adj_cost")
    lagrangian = ca.dot(adj_zn, zn) + adj_cost * cost
    adj_outs = [ca.gradient(lagrangian, zs), ca.gradient(lagrangian, cs)] + [
        ca.SX(ca.Sparsity(e.size1(), e.size2())) for e in (P, S, wy)]
    adj_out_names = [f"adj_{n}" for n in in_names]
    adj_ins = inputs + [empty_like(o) for o in outputs] + [adj_zn, adj_cost]
    adj_in_names = in_names + [f"out_{n}" for n in out_names] + ["adj_zn", "adj_cost"]
    adj_name = f"adj1_{fname}"
    adj = ca.Function(adj_name, adj_ins, adj_outs, adj_in_names, adj_out_names)
    # derivatives with respect to zs and cs only; of the adjoint, the Hessian blocks (zs, cs) and the
    # transposed Jacobian (adj_zn, adj_cost) are its only nonzero ones
    functions = (f, jacobian_function(fname, inputs, in_names, outputs, out_names, (0, 1)),
                 adj, jacobian_function(adj_name, adj_ins, adj_in_names, adj_outs, adj_out_names, (0, 1, 7, 8)))
    library = compiled_functions_library(functions, f"{name}_fatrop", "the FATROP bound's sample functions")
    if library is None:
        return f  # CasADi's own AD of the SX function: the same numbers, interpreted
    return ca.external(fname, library)


def sample_function(problem: BoundProblem) -> Any:
    """:func:`differentiable_sample` of ``problem``'s plant (cached on the problem; the library on disk)."""
    cached = problem._cache.get("fatrop_sample")
    if cached is None:
        cached = differentiable_sample(problem.unit_model, problem.steps_per_sample, problem.dt,
                                       float(problem.damper.c_max))
        problem._cache["fatrop_sample"] = cached
    return cached


def fatrop_options(overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """FATROP's options: :data:`DEFAULT_FATROP`, then ``overrides``, checked against FATROP itself.

    FATROP reads its options only when it solves, and CasADi converts a float given for an
    integer option silently, so each name and value is tried here on a two-variable problem
    (milliseconds) and a bad one is reported by name before the real NLP is built.

    Raises
    ------
    ValueError
        An option FATROP does not know, or a value of the wrong type (the message names the option).
    """
    options = dict(DEFAULT_FATROP)
    options.update(overrides or {})
    for key, value in options.items():
        if not isinstance(key, str):
            raise ValueError(f"fatrop_options: option names must be strings, got {key!r}")
        if isinstance(value, float) and key in _INTEGER_OPTIONS and not value.is_integer():
            raise ValueError(f"fatrop_options: {key} must be an integer, got {value!r}")
        if key == "print_level":  # the probe would print at the level asked for
            if not isinstance(value, int) or isinstance(value, bool):
                raise ValueError(f"fatrop_options: print_level must be an integer, got {value!r}")
            continue
        _probe({key: value})
    return options


#: FATROP options that are integers (CasADi would truncate a float given for them).
_INTEGER_OPTIONS = ("max_iter", "print_level", "acceptable_iter", "max_soc", "linsol_it_ref")


def _probe(options: dict[str, Any]) -> None:
    """Solve a two-stage toy problem with ``options`` (one name), turning FATROP's errors into ValueError."""
    import casadi as ca

    x = ca.MX.sym("x", 2)
    probe = ca.nlpsol("fatrop_option_probe", "fatrop", {"x": x, "f": ca.sumsqr(x), "g": x[1] - x[0]},
                      {"structure_detection": "manual", "N": 1, "nx": [1, 1], "nu": [0, 0], "ng": [0, 0],
                       "fatrop": {"print_level": 0, "max_iter": 1, **options}, "print_time": False})
    try:
        probe(x0=[1.0, 1.0], lbg=0.0, ubg=0.0)
    except RuntimeError as error:
        (name, value), = options.items()
        if "not supported" in str(error):
            raise ValueError(f"fatrop_options: FATROP has no option {name!r}") from None
        raise ValueError(f"fatrop_options: {name}={value!r} is not accepted by FATROP (wrong type?): "
                         f"{str(error).splitlines()[-1]}") from None


def solve_nlp_fatrop(problem: BoundProblem, first: int, start: Any, travel_limit: float, options: dict[str, Any], *,
                     scale_z: np.ndarray, J_ref: float) -> Any:
    """FATROP on samples ``first .. first + len(start.c)`` from the state ``start.z[0]`` (held fixed).

    The arguments and the result (:class:`experiments.bound.semiactive.NlpSolution`) are those of
    :func:`experiments.bound.semiactive.solve_nlp`, except that ``lam_g`` is in FATROP's stage-wise
    row order (gap of sample 0, then per sample ``k >= 1`` its gap and the limit rows of ``zs_k``, then
    the limit rows of ``zs_N``), and ``options`` are FATROP's (:func:`fatrop_options`).
    """
    import casadi as ca

    from experiments.bound.semiactive import NlpSolution, stepper

    begin = time.perf_counter()
    s = stepper(problem)
    model = problem.model
    N, n_z, n_c = len(start.c), model.n_z, model.n_corners
    if N < 2:
        raise ValueError(f"start: FATROP needs at least 2 samples, got {N}")
    n_w = n_z + n_c
    n_p = s.functions.n_p
    sample = sample_function(problem)
    x = ca.MX.sym("x", N * n_w + n_z)
    W = ca.reshape(x[:n_w * N], n_w, N)
    Zs, Cs = W[:n_z, :], W[n_z:, :]
    Z_next = ca.horzcat(Zs[:, 1:], x[n_w * N:])
    P = ca.DM(s.P[:, first * n_p:(first + N) * n_p])
    zn, cost = sample.map(N)(Zs, Cs, P, ca.DM(np.asarray(scale_z, float)), ca.DM(np.asarray(s.wy, float)))
    f = ca.sum2(cost) / J_ref
    gaps = Z_next - zn  # column k: x_{k+1} - F(x_k, u_k), the sign FATROP's Riccati recursion wants
    rows, lower, upper = [model.C_def * scale_z / travel_limit], [-np.ones((N, n_c))], [np.ones((N, n_c))]
    if problem.tire_load_limit is not None:
        denominator = (model.static_loads * problem.tire_load_limit)[:, None]
        road_term = (s.sample_road[first + 1:first + N + 1] @ model.D_tire.T) / denominator.T  # (N, n_c)
        rows.append(model.C_tire * scale_z / denominator)
        lower.append(-1.0 - road_term), upper.append(1.0 - road_term)
    A = np.vstack(rows)
    n_l = A.shape[0]
    limits = ca.mtimes(ca.DM(A), Z_next)  # column k - 1: the limit rows of zs_k (stage k)
    lower, upper = np.hstack(lower), np.hstack(upper)  # (N, n_l), row k - 1: zs_k
    # stage-wise rows: gap 0 (stage 0 has no limit rows: zs_0 is fixed), [gap k; limits of zs_k] for
    # k = 1 .. N - 1, then the limits of zs_N (the last stage has no gap)
    g = ca.vertcat(gaps[:, 0], ca.vec(ca.vertcat(gaps[:, 1:], limits[:, :N - 1])), limits[:, N - 1])
    zeros = np.zeros((N - 1, n_z))
    lbg = np.concatenate([np.zeros(n_z), np.hstack([zeros, lower[:N - 1]]).ravel(), lower[N - 1]])
    ubg = np.concatenate([np.zeros(n_z), np.hstack([zeros, upper[:N - 1]]).ravel(), upper[N - 1]])
    lbx = np.full(N * n_w + n_z, -np.inf)
    ubx = np.full(N * n_w + n_z, np.inf)
    lbx[:n_z] = ubx[:n_z] = start.z[0] / scale_z
    for k in range(N):
        lbx[k * n_w + n_z:(k + 1) * n_w] = problem.damper.c_min / C_SCALE
        ubx[k * n_w + n_z:(k + 1) * n_w] = problem.damper.c_max / C_SCALE
    W0 = np.vstack([start.z[:N].T / scale_z[:, None], start.c.T / C_SCALE])  # (n_w, N)
    x0 = np.concatenate([W0.ravel(order="F"), start.z[N] / scale_z])
    structure = {"structure_detection": "manual", "N": N, "nx": [n_z] * (N + 1), "nu": [n_c] * N + [0],
                 "ng": [0] + [n_l] * N}
    solver = ca.nlpsol("semiactive_bound_fatrop", "fatrop", {"x": x, "f": f, "g": g},
                       {**structure, "fatrop": dict(options), "print_time": False})
    try:
        solution = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    except RuntimeError as error:
        raise RuntimeError(f"FATROP failed on {problem.name!r} (samples {first}..{first + N}): {error}") from None
    stats = solver.stats()
    flag = int(stats.get("return_status", -1))  # FATROP's return flag: 0 converged, 1 iteration budget
    status = FATROP_STATUS.get(flag, f"FATROP return flag {flag}")
    xs = np.asarray(solution["x"]).ravel()
    W = xs[:N * n_w].reshape(N, n_w)
    return NlpSolution(c=W[:, n_z:] * C_SCALE, x=xs, lam_x=np.asarray(solution["lam_x"]).ravel(),
                       lam_g=np.asarray(solution["lam_g"]).ravel(), objective=float(solution["f"]) * J_ref,
                       status=status, success=bool(stats.get("success", False)),
                       iterations=int(stats.get("iter_count", -1)), seconds=time.perf_counter() - begin)


def solve_semiactive_fatrop(problem: BoundProblem, start_c: np.ndarray, travel_limit: float, *,
                            fatrop_overrides: dict[str, Any] | None = None, label: str = "start") -> Any:
    """The whole-road bound solved by FATROP from the schedule ``start_c``, re-simulated and checked.

    The scaling is :func:`experiments.bound.semiactive.solve_semiactive`'s (states by their range
    on the start's trajectory, the objective by the start's value), so the two solvers solve the
    same scaled NLP.

    Parameters
    ----------
    problem : BoundProblem
    start_c : ndarray, shape (N, n_corners)
        Coefficient schedule to start from [N s/m].
    travel_limit : float
        ``|x_def|`` bound [m].
    fatrop_overrides : dict, optional
        Overrides of :data:`DEFAULT_FATROP` (checked by :func:`fatrop_options`).
    label : str
        Name of the start (reported in the result).

    Returns
    -------
    experiments.bound.semiactive.SemiActiveOptimum
        ``method`` is ``"whole road, FATROP"``.

    Raises
    ------
    ValueError
        A bad FATROP option (named), or ``start_c`` of the wrong shape.
    experiments.bound.semiactive.BoundInfeasible
        The re-simulated schedule violates a limit.
    """
    from experiments.bound.semiactive import checked_optimum, state_scales, stepper

    options = fatrop_options(fatrop_overrides)
    shape = (problem.n_samples, problem.model.n_corners)
    start_c = np.asarray(start_c, float)
    if start_c.shape != shape:
        raise ValueError(f"start_c must have shape {shape}, got {start_c.shape}")
    start = stepper(problem).rollout(start_c)
    J_ref = max(start.mean_square, 1e-30) * problem.duration  # the NLP sums the samples' costs
    solution = solve_nlp_fatrop(problem, 0, start, travel_limit, options, scale_z=state_scales(start.z),
                                J_ref=J_ref)
    return checked_optimum(problem, solution, label, travel_limit, method="whole road, FATROP")
