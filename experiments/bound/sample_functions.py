"""The semi-active OCP's per-sample functions and their exact derivatives, compiled once and cached.

The NLP of :mod:`experiments.bound.semiactive` is a chain of identical
controller samples. Its derivatives are therefore assembled from three small
per-sample functions of the *scaled* variables ``w = [z / S; c / C_SCALE]``
(``S`` the state scales, an input, so one compiled library serves every road):

* ``eval``: ``(zs, cs, P, S, wy) -> (z_next / S, cost)`` (``wy`` the weights of the
  performance output's rows, an input too);
* ``grad``: the gradient of ``cost`` with respect to ``w`` (reverse mode, for IPOPT's ``grad_f``);
* ``jac``: the dense Jacobian of ``[z_next / S; cost]`` with respect to ``w``;
* ``hess``: the dense Hessian of ``sigma cost + lam' (z_next / S)`` with respect to ``w``.

built on :meth:`controllers.ride_ocp.RideModel.casadi_sample` and written to C in
one file, compiled by ``gcc -O1`` into ``$SEMIACTIVE_CACHE_DIR/nlp`` under the
SHA-256 of the code (the compile takes seconds to a minute for a 12-corner
vehicle, once). Without a C compiler, or with ``SEMIACTIVE_NO_JIT=1``, the
same functions are used interpreted by CasADi's virtual machine (slower, the
same numbers). IPOPT gets them through ``nlpsol``'s ``grad_f``, ``jac_g`` and
``hess_lag`` options, ``map``-ped over the samples (:func:`mapped_nlp_functions`),
so no derivative of the whole horizon is ever generated.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from typing import Any

#: Coefficient scale [N s/m per unit] of the decision variable (kN s/m).
C_SCALE = 1e3


@dataclass(frozen=True)
class SampleFunctions:
    """The three per-sample functions (CasADi ``Function`` objects, compiled or not).

    Attributes
    ----------
    eval, grad, jac, hess : casadi.Function
        See the module docstring.
    n_z, n_c, n_p : int
        States, corners, road-coefficient columns per sample.
    compiled : bool
        Whether they run as compiled C.
    library : str or None
        Path of the shared library.
    """

    eval: Any
    grad: Any
    jac: Any
    hess: Any
    n_z: int
    n_c: int
    n_p: int
    compiled: bool
    library: str | None


def build_sample_functions(model: Any, m: int, h: float, c_max: float, *, compile: bool = True,
                           name: str = "ride") -> SampleFunctions:
    """The functions of the module docstring for ``model`` (a :class:`controllers.ride_ocp.RideModel`).

    Parameters
    ----------
    model : RideModel
    m : int
        Harness steps per controller sample.
    h : float
        Harness step [s].
    c_max : float
        Largest damping coefficient [N s/m] (sets the Taylor order).
    compile : bool
        Compile to C when a compiler is available (``SEMIACTIVE_NO_JIT=1`` turns it off).
    name : str
        Prefix of the function names.
    """
    import casadi as ca

    (zs, cs, P, S, wy), (zn, cost) = scaled_sample(model, m, h, c_max)
    n_z, n_c, n_p = model.n_z, model.n_corners, P.size2()
    sigma = ca.SX.sym("sigma")
    lam = ca.SX.sym("lam", n_z)
    w = ca.vertcat(zs, cs)
    values = ca.vertcat(zn, cost)
    jacobian = ca.densify(ca.jacobian(values, w))
    hessian = ca.densify(ca.hessian(sigma * cost + ca.dot(lam, zn), w)[0])
    f_eval = ca.Function(f"{name}_eval", [zs, cs, P, S, wy], [zn, cost], ["zs", "cs", "P", "S", "wy"],
                         ["zn", "cost"])
    f_grad = ca.Function(f"{name}_grad", [zs, cs, P, S, wy], [ca.gradient(cost, w)], ["zs", "cs", "P", "S", "wy"],
                         ["grad"])
    f_jac = ca.Function(f"{name}_jac", [zs, cs, P, S, wy], [jacobian], ["zs", "cs", "P", "S", "wy"], ["jac"])
    f_hess = ca.Function(f"{name}_hess", [zs, cs, P, S, wy, sigma, lam], [hessian],
                         ["zs", "cs", "P", "S", "wy", "sigma", "lam"], ["hess"])
    functions = (f_eval, f_grad, f_jac, f_hess)
    library = compiled_functions_library(functions, name, "the bound's sample functions") if compile else None
    if library is None:
        return SampleFunctions(*functions, n_z=n_z, n_c=n_c, n_p=n_p, compiled=False, library=None)
    loaded = tuple(ca.external(f.name(), str(library)) for f in functions)
    return SampleFunctions(*loaded, n_z=n_z, n_c=n_c, n_p=n_p, compiled=True, library=str(library))


def scaled_sample(model: Any, m: int, h: float, c_max: float) -> tuple[tuple[Any, ...], tuple[Any, Any]]:
    """One controller sample of ``model`` in the NLP's scaled variables, as CasADi SX expressions.

    Returns ``(zs, cs, P, S, wy), (zn, cost)``: the symbols (scaled state (n_z,), coefficients in
    kN s/m (n_corners,), road coefficients (n_r, n_p), state scales (n_z,), output-row weights (n_y,))
    and the scaled next state ``z_next / S`` and the sample's cost, of
    :meth:`controllers.ride_ocp.RideModel.casadi_sample`.
    """
    import casadi as ca

    sample = model.casadi_sample(m, h, c_max, output_weights=True)
    zs, cs = ca.SX.sym("zs", model.n_z), ca.SX.sym("cs", model.n_corners)
    P = ca.SX.sym("P", model.n_r, sample.size_in(2)[1])
    S, wy = ca.SX.sym("S", model.n_z), ca.SX.sym("wy", model.H0.shape[0])
    z_next, cost = sample(zs * S, cs * C_SCALE, P, wy)
    return (zs, cs, P, S, wy), (z_next / S, cost)


def compiled_functions_library(functions: tuple[Any, ...], name: str, what: str) -> str | None:
    """Generate the C code of ``functions`` in one file, compile it once, return the cached library path.

    None (use the functions interpreted) without a C compiler (``$CC``, default gcc) or with
    ``SEMIACTIVE_NO_JIT=1``. ``what`` names the library in compile messages.
    """
    import casadi as ca

    from controllers.ride_ocp import compiled_library

    compiler = os.environ.get("CC", "gcc")
    if os.environ.get("SEMIACTIVE_NO_JIT") or shutil.which(compiler) is None:
        return None
    with tempfile.TemporaryDirectory() as folder:
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for function in functions:
            generator.add(function)
        generator.generate(folder + os.sep)
        return str(compiled_library(os.path.join(folder, f"{name}.c"), name, compiler, what=what))


@dataclass(frozen=True)
class NlpFunctions:
    """What ``nlpsol`` needs: the NLP's expressions and the three derivative functions.

    Variable layout: ``x = [w_0, w_1, ..., w_{N-1}, zs_N]`` with ``w_k = [zs_k; cs_k]``
    (interleaved, so that every derivative block is contiguous). Constraints:
    ``g = [defects (n_z N); linear rows]``, the defect of sample ``k`` being
    ``z_next(w_k) / S - zs_{k+1}``.
    """

    x: Any
    f: Any
    g: Any
    grad_f: Any
    jac_g: Any
    hess_lag: Any


def mapped_nlp_functions(functions: SampleFunctions, N: int, P: Any, S: Any, wy: Any, J_ref: float,
                         linear_rows: Any) -> NlpFunctions:
    """Assemble the NLP of ``N`` samples from the per-sample functions, ``map``-ped.

    Parameters
    ----------
    functions : SampleFunctions
    N : int
        Samples.
    P : ndarray, shape (n_r, N n_p)
        Road coefficients per sample.
    S : ndarray, shape (n_z,)
        State scales.
    wy : ndarray, shape (n_y,)
        Weights of the performance output's rows.
    J_ref : float
        Objective scale: ``f = sum_k cost_k / J_ref``.
    linear_rows : scipy.sparse matrix or ndarray, shape (n_lin, len(x))
        Linear constraint rows (travel and tyre-load limits) in the variable layout above.
    """
    import casadi as ca
    import numpy as np
    import scipy.sparse as sp

    n_z, n_c = functions.n_z, functions.n_c
    n_w = n_z + n_c
    n_x = n_w * N + n_z
    x = ca.MX.sym("x", n_x)
    p = ca.MX.sym("p", 0)
    W = ca.reshape(x[:n_w * N], n_w, N)
    Zs, Cs = W[:n_z, :], W[n_z:, :]
    Z_next = ca.horzcat(Zs[:, 1:], x[n_w * N:]) if N > 1 else x[n_w * N:]
    P_dm, S_dm, wy_dm = ca.DM(P), ca.DM(np.asarray(S, float)), ca.DM(np.asarray(wy, float))
    zn, cost = functions.eval.map(N)(Zs, Cs, P_dm, S_dm, wy_dm)
    A = sp.csc_matrix(linear_rows)
    A_dm = ca.DM(ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(), A.indices.tolist()), A.data.tolist())
    f = ca.sum2(cost) / J_ref
    g = ca.vertcat(ca.vec(zn - Z_next), ca.mtimes(A_dm, x))

    # Jacobian: dense n_z x n_w blocks on the block diagonal (rows of sample k, columns of w_k), -I for zs_{k+1}
    jac = functions.jac.map(N)(Zs, Cs, P_dm, S_dm, wy_dm)  # (n_z + 1, n_w N)
    rows = (np.arange(N)[:, None, None] * n_z + np.arange(n_z)[None, None, :]).repeat(n_w, axis=1)
    cols = (np.arange(N)[:, None, None] * n_w + np.arange(n_w)[None, :, None]).repeat(n_z, axis=2)
    block = ca.Sparsity.triplet(n_z * N + A.shape[0], n_x, rows.ravel().tolist(), cols.ravel().tolist())
    # triplet() orders the nonzeros column-major, which is the column-major order of the dense blocks
    defect_part = ca.MX(block, ca.vec(jac[:n_z, :]))
    eye_rows = np.arange(n_z * N)
    eye_cols = (np.arange(N)[:, None] + 1) * n_w + np.arange(n_z)[None, :]
    eye_cols[-1] = n_w * N + np.arange(n_z)
    minus_eye = sp.csc_matrix((-np.ones(n_z * N), (eye_rows, eye_cols.ravel())), shape=(n_z * N, n_x))
    constant = sp.vstack([minus_eye, A]).tocsc()
    constant_dm = ca.DM(ca.Sparsity(constant.shape[0], constant.shape[1], constant.indptr.tolist(),
                                    constant.indices.tolist()), constant.data.tolist())
    jac_g = ca.Function("jac_g", [x, p], [g, defect_part + constant_dm], ["x", "p"], ["g", "jac_g_x"])
    gradient = functions.grad.map(N)(Zs, Cs, P_dm, S_dm, wy_dm)  # (n_w, N)
    grad = ca.vertcat(ca.vec(gradient) / J_ref, ca.MX.zeros(n_z))
    grad_f = ca.Function("grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad_f_x"])

    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", g.shape[0])
    hess = functions.hess.map(N)(Zs, Cs, P_dm, S_dm, wy_dm, lam_f / J_ref, ca.reshape(lam_g[:n_z * N], n_z, N))
    rows = (np.arange(N)[:, None, None] * n_w + np.arange(n_w)[None, None, :]).repeat(n_w, axis=1)
    cols = (np.arange(N)[:, None, None] * n_w + np.arange(n_w)[None, :, None]).repeat(n_w, axis=2)
    upper = rows <= cols
    hess_sparsity = ca.Sparsity.triplet(n_x, n_x, rows[upper].tolist(), cols[upper].tolist())
    # the upper triangle of each dense block, column-major: the same order as triplet()'s
    mask = np.triu(np.ones((n_w, n_w), bool))
    order = np.flatnonzero(mask.T.ravel())  # column-major positions of the upper triangle in one block
    index = (np.arange(N)[:, None] * n_w * n_w + order[None, :]).ravel()
    hess_nz = ca.vec(hess)[index.tolist()]
    hess_lag = ca.Function("hess_lag", [x, p, lam_f, lam_g], [ca.MX(hess_sparsity, hess_nz)],
                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
    return NlpFunctions(x=x, f=f, g=g, grad_f=grad_f, jac_g=jac_g, hess_lag=hess_lag)


class NativeCall:
    """A function of a compiled library called through ctypes on preallocated NumPy buffers.

    CasADi's Python call of a small function costs about 0.2 ms of argument and result
    conversion (DM <-> NumPy), more than the 3-170 µs the compiled 6-axle sample functions
    themselves take (eval, jac, hess; timed by a script, tenth session); this calls the generated C entry point (CasADi's ``name(arg, res, iw, w, mem)``
    ABI) directly. Inputs and outputs are dense, column-major.

    Parameters
    ----------
    library : str
        Path of the shared library (:attr:`SampleFunctions.library`).
    function : casadi.Function
        The loaded function (``ca.external``), for its name and dimensions; every input and
        output must be dense.
    """

    def __init__(self, library: str, function: Any) -> None:
        import ctypes

        import numpy as np

        for i in range(function.n_in()):
            if not function.sparsity_in(i).is_dense():
                raise ValueError(f"{function.name()}: input {i} is not dense")
        for i in range(function.n_out()):
            if not function.sparsity_out(i).is_dense():
                raise ValueError(f"{function.name()}: output {i} is not dense")
        self._lib = ctypes.CDLL(library)
        name = function.name()
        casadi_int = ctypes.c_longlong  # CasADi's generated code: casadi_int is long long
        sizes = [casadi_int() for _ in range(4)]
        work = getattr(self._lib, f"{name}_work")
        work.argtypes = [ctypes.POINTER(casadi_int)] * 4
        if work(*[ctypes.byref(s) for s in sizes]) != 0:
            raise RuntimeError(f"{name}_work failed")
        n_arg, n_res, n_iw, n_w = (int(s.value) for s in sizes)
        self._iw = np.zeros(max(n_iw, 1), np.int64)
        self._w = np.zeros(max(n_w, 1))
        self.inputs = [np.zeros(function.sparsity_in(i).numel()) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.sparsity_out(i).numel()) for i in range(function.n_out())]
        self._arg = (ctypes.c_void_p * max(n_arg, function.n_in()))()
        self._res = (ctypes.c_void_p * max(n_res, function.n_out()))()
        for i, a in enumerate(self.inputs):
            self._arg[i] = a.ctypes.data
        for i, a in enumerate(self.outputs):
            self._res[i] = a.ctypes.data
        self._function = getattr(self._lib, name)
        self._function.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        self._function.restype = ctypes.c_int
        self._call_args = (ctypes.addressof(self._arg), ctypes.addressof(self._res), self._iw.ctypes.data,
                           self._w.ctypes.data, 0)
        self.name = name

    def point_input(self, i: int, array: Any) -> None:
        """Read input ``i`` from ``array`` (float64, contiguous, kept alive by the caller) instead of its buffer."""
        self._arg[i] = array.ctypes.data

    def __call__(self) -> None:
        """Evaluate on the current input buffers into :attr:`outputs`."""
        if self._function(*self._call_args) != 0:
            raise RuntimeError(f"{self.name} failed")
