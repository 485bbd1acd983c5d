"""A controller period as C code over *lanes* of cases: the batch path's vectorized kernel.

CasADi's code generator writes one case's period as scalar C; a batch is
then that function called case after case, one scalar instruction at a
time. Here the same SX instruction list (the period of
:func:`experiments.harness.casadi_engine._build_period`, read through
``Function.instruction_*``) is written with every work variable a SIMD vector
of cases (GCC/Clang vector extensions, exactly one register wide: AVX2 holds
4 cases; a wider type would be lowered piecewise, its comparisons even to
scalar code), so each instruction becomes one SIMD instruction. A lane group
of ``LANES`` cases is one vector or several interleaved. The kernel runs a whole case batch for the whole run in one C
call: the state of a lane group stays in L1 cache from the first period to
the last, the road is read in place from each case's own sample array (cases
that share a road share the array: common random numbers cost no copy), and
``ctypes`` releases the GIL, so Python threads each running a share of the
lane groups scale with the cores.

Arithmetic is the instruction list's, in its order, with IEEE semantics
(``-ffp-contract=off``: no fused multiply-add), so a lane computes what
CasADi's own compiled code computes for that case, to the last bit, except
for NaN handling in ``fmin`` / ``fmax`` (written as comparisons so that they
vectorize); the batch path detects non-finite states separately.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

#: C flags. -O3 schedules the straight-line period best (measured: ~10 % less time than -O1 and a 6-axle
#: compile ~20 % longer); -march=native picks the machine's SIMD (the library cache is keyed on the CPU,
#: see :func:`_cpu_identity`); -ffp-contract=off keeps IEEE rounding (no FMA) so results match the scalar
#: compiled engine to the bit (fused multiply-adds were measured no faster); -fno-math-errno lets sqrt
#: vectorize.
C_FLAGS = ("-shared", "-fPIC", "-O3", "-march=native", "-ffp-contract=off", "-fno-math-errno")

# Each operation on vectors of LANES doubles (GCC/Clang vector extensions: one SIMD instruction or two,
# no loop for the compiler to vectorize, so a period of 30 000 instructions compiles in seconds).
# Comparisons give integer masks (-1 / 0); B(mask) turns one into 1.0 / 0.0, SEL(mask, a, b) picks.
_UNARY = {
    ca.OP_ASSIGN: "{0}", ca.OP_NEG: "(-{0})", ca.OP_SQ: "({0}*{0})", ca.OP_TWICE: "(2.*{0})",
    ca.OP_INV: "(1./{0})", ca.OP_FABS: "((vd)((vl){0} & ABS))", ca.OP_NOT: "B({0}==0.)",
    ca.OP_SQRT: "EACH(sqrt, {0})", ca.OP_FLOOR: "EACH(floor, {0})", ca.OP_CEIL: "EACH(ceil, {0})",
    ca.OP_EXP: "EACH(exp, {0})", ca.OP_LOG: "EACH(log, {0})", ca.OP_SIN: "EACH(sin, {0})",
    ca.OP_COS: "EACH(cos, {0})", ca.OP_TAN: "EACH(tan, {0})", ca.OP_ASIN: "EACH(asin, {0})",
    ca.OP_ACOS: "EACH(acos, {0})", ca.OP_ATAN: "EACH(atan, {0})", ca.OP_SINH: "EACH(sinh, {0})",
    ca.OP_COSH: "EACH(cosh, {0})", ca.OP_TANH: "EACH(tanh, {0})", ca.OP_ERF: "EACH(erf, {0})",
    ca.OP_SIGN: "EACH(sign1, {0})",
}
_BINARY = {
    ca.OP_ADD: "({0}+{1})", ca.OP_SUB: "({0}-{1})", ca.OP_MUL: "({0}*{1})", ca.OP_DIV: "({0}/{1})",
    ca.OP_LT: "B({0}<{1})", ca.OP_LE: "B({0}<={1})", ca.OP_EQ: "B({0}=={1})", ca.OP_NE: "B({0}!={1})",
    ca.OP_AND: "B(({0}!=0.) & ({1}!=0.))", ca.OP_OR: "B(({0}!=0.) | ({1}!=0.))",
    # fmin / fmax as comparisons (they vectorize; they differ from C's only for NaN operands)
    ca.OP_FMIN: "SEL({1}<{0}, {1}, {0})", ca.OP_FMAX: "SEL({1}>{0}, {1}, {0})",
    ca.OP_IF_ELSE_ZERO: "SEL({0}==0., ZERO, {1})",
    ca.OP_POW: "EACH2(pow, {0}, {1})", ca.OP_CONSTPOW: "EACH2(pow, {0}, {1})",
    ca.OP_ATAN2: "EACH2(atan2, {0}, {1})", ca.OP_FMOD: "EACH2(fmod, {0}, {1})",
    ca.OP_COPYSIGN: "EACH2(copysign, {0}, {1})", ca.OP_HYPOT: "EACH2(hypot, {0}, {1})",
}


class UnsupportedPeriod(ValueError):
    """The period uses an operation the lane code generator does not write (the caller falls back)."""


def _literal(value: float) -> str:
    if np.isnan(value):
        return "NAN"
    if np.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    return float(value).hex()  # exact


def vector_width(cpu: str | None = None) -> int:
    """Doubles per native SIMD register of this machine's C compiler target: 4 with AVX (x86), else 2.

    The generated code's vector type is exactly one register wide: GCC lowers wider vector-extension
    types piecewise, and the comparisons of a type two registers wide to scalar compares and inserts
    (measured: twice the instructions of a quarter-car period).
    """
    text = _cpu_identity() if cpu is None else cpu
    flags = next((line.split(":", 1)[1] for line in text.splitlines()
                  if ":" in line and line.split(":", 1)[0].strip() == "flags"), "")
    return 4 if "avx" in flags.split() else 2


def lanes_for(work_size: int, width: int | None = None) -> int:
    """Cases per lane group: one vector (:func:`vector_width`). ``work_size`` (the period's work
    array) is accepted for a choice that depends on it: interleaving two or three vectors per group
    (``generate(lanes=k * width)``) was measured no faster on the development machine, whose code
    is throughput-bound rather than latency-bound."""
    return vector_width() if width is None else int(width)


def generate(period: ca.Function, *, lanes: int, steps_per_sample: int, dt: float, n_corners: int,
             width: int | None = None) -> str:
    """C source of ``semiactive_lanes``: the period of every case of a lane group, over the whole run.

    ``period`` is ``(s, r, t0, p) -> s_next`` with dense inputs (the batch path's period). A lane
    group is ``lanes = width * unroll`` cases: every instruction is written ``unroll`` times, once
    per vector of ``width`` cases (independent chains the processor overlaps). The generated
    function::

        void semiactive_lanes(long long n_groups, long long n_periods,
                              const double *s0,   /* (n_groups, n_s, LANES) */
                              double *s_end,      /* (n_groups, n_s, LANES) */
                              const double *p,    /* (n_groups, n_p, LANES) */
                              const double *const *roads,  /* n_groups * LANES arrays (rows, n_corners) */
                              const long long *last,       /* last road row of every lane */
                              const double *const *noise)  /* n_groups * LANES arrays (samples, n_noise) */

    runs ``n_periods`` periods; period ``j`` starts at ``t0 = (j * m) * dt`` and reads road rows
    ``j m ... j m + m`` of each lane, clamped to that lane's last row (the padding of a shorter
    case: the road held at its last value, metrics masked by the period itself), then the
    measurement noise of sample ``j`` (the period's road input ends with it; none without noise).
    """
    width = vector_width() if width is None else int(width)
    if lanes % width:
        raise ValueError(f"lanes={lanes} is not a multiple of the vector width {width}")
    unroll = lanes // width
    if period.n_in() != 4 or period.n_out() != 1:
        raise UnsupportedPeriod("the lane generator expects a period (s, r, t0, p) -> s_next")
    for i in range(4):
        if not period.sparsity_in(i).is_dense():
            raise UnsupportedPeriod(f"period input {i} is not dense")
    if not period.sparsity_out(0).is_dense():
        raise UnsupportedPeriod("period output is not dense")
    n_s, n_r, n_p = period.nnz_in(0), period.nnz_in(1), period.nnz_in(3)
    m, n_c = int(steps_per_sample), int(n_corners)
    n_noise = n_r - n_c * (m + 1)  # the road of the period's steps, then the sample's measurement noise
    if n_noise < 0:
        raise UnsupportedPeriod(f"period road input has {n_r} entries, expected at least {n_c * (m + 1)}")
    suffixes = [chr(ord("a") + u) for u in range(unroll)]
    inputs = ("s[{0}]", "r[{0}]", "SPLAT(t0)", "p[{0}]")

    def each(template: str) -> str:  # one statement per vector of the group: {u} its index, {x} its suffix
        return " ".join(template.format(u=u, x=x) for u, x in enumerate(suffixes))

    body = []
    for k in range(period.n_instructions()):
        op = period.instruction_id(k)
        if op == ca.OP_INPUT:
            (arg, nz), (out,) = period.instruction_input(k), period.instruction_output(k)
            source = inputs[arg].format(f"{nz * unroll}+{{u}}")
            body.append(each(f"w{out}{{x}}={source};"))
        elif op == ca.OP_OUTPUT:
            (work,), (_, nz) = period.instruction_input(k), period.instruction_output(k)
            body.append(each(f"sn[{nz * unroll}+{{u}}]=w{work}{{x}};"))
        elif op == ca.OP_CONST:
            (out,) = period.instruction_output(k)
            body.append(each(f"w{out}{{x}}=SPLAT({_literal(period.instruction_constant(k))});"))
        elif op in _UNARY:
            (a, *_), (out,) = period.instruction_input(k), period.instruction_output(k)
            body.append(each(f"w{out}{{x}}=" + _UNARY[op].format(f"w{a}{{x}}") + ";"))
        elif op in _BINARY:
            (a, b), (out,) = period.instruction_input(k), period.instruction_output(k)
            body.append(each(f"w{out}{{x}}=" + _BINARY[op].format(f"w{a}{{x}}", f"w{b}{{x}}") + ";"))
        else:
            names = {getattr(ca, name): name for name in dir(ca) if name.startswith("OP_")}
            raise UnsupportedPeriod(f"operation {names.get(op, op)} in the period")
    n_w = max(period.sz_w(), 1)
    variables = [f"w{i}{x}" for i in range(n_w) for x in suffixes]
    declarations = "\n    ".join("vd " + ", ".join(variables[j:j + 16]) + ";" for j in range(0, len(variables), 16))
    code = "\n    ".join(body)
    return f"""/* generated by experiments.harness.lanes: one controller period over {lanes} lanes of cases */
#include <math.h>
#include <string.h>
#define LANES {lanes}
#define WIDTH {width}
#define NS {n_s}
#define NR {n_r}
#define NP {n_p}
#define M {m}
#define NC {n_c}
#define NN {n_noise}
typedef double vd __attribute__((vector_size(WIDTH * 8)));
typedef long long vl __attribute__((vector_size(WIDTH * 8)));
static const vd ONE = {{{", ".join(["1.0"] * width)}}};
static const vd ZERO = {{{", ".join(["0.0"] * width)}}};
static const vl ABS = {{{", ".join(["0x7fffffffffffffffLL"] * width)}}};
#define SPLAT(c) (ZERO + (c))
#define B(mask) ((vd)((vl)ONE & (mask)))
#define SEL(mask, a, b) ((vd)(((vl)(a) & (mask)) | ((vl)(b) & ~(mask))))
static inline double sign1(double x) {{ return x < 0 ? -1. : (x > 0 ? 1. : x); }}
#define LANE(v, q, l) ((v)[(q) * (LANES / WIDTH) + (l) / WIDTH][(l) % WIDTH])
#define EACH(f, a) ({{ vd a_ = (a), r_; for (int i_ = 0; i_ < WIDTH; ++i_) r_[i_] = f(a_[i_]); r_; }})
#define EACH2(f, a, b) ({{ vd a_ = (a), b_ = (b), r_; \
    for (int i_ = 0; i_ < WIDTH; ++i_) r_[i_] = f(a_[i_], b_[i_]); r_; }})

static inline void period(const vd *s, vd *sn, const vd *r, double t0, const vd *p) {{
    {declarations}
    {code}
}}

void semiactive_lanes(long long n_groups, long long n_periods, const double *s0, double *s_end,
                      const double *p_in, const double *const *roads, const long long *last,
                      const double *const *noises) {{
    static const double dt = {_literal(dt)};
    long long g, j;
    int i, c, l;
    for (g = 0; g < n_groups; ++g) {{
        /* row q of a (rows, LANES) array: vectors [q * LANES / WIDTH + u], u < LANES / WIDTH */
        vd s[NS * LANES / WIDTH], sn[NS * LANES / WIDTH], r[NR * LANES / WIDTH], p[NP * LANES / WIDTH];
        const double *const *road = roads + g * LANES;
        const long long *end = last + g * LANES;
        const double *const *noise = NN > 0 ? noises + g * LANES : 0;
        memcpy(s, s0 + g * NS * LANES, sizeof s);
        memcpy(p, p_in + g * NP * LANES, sizeof p);
        for (j = 0; j < n_periods; ++j) {{
            for (i = 0; i <= M; ++i) {{
                for (l = 0; l < LANES; ++l) {{
                    long long row = j * M + i;
                    const double *at = road[l] + (row < end[l] ? row : end[l]) * NC;
                    for (c = 0; c < NC; ++c) LANE(r, i * NC + c, l) = at[c];
                }}
            }}
            for (l = 0; l < LANES && NN > 0; ++l) {{  /* the sample's noise (held at the last sample) */
                long long sample = j < end[l] / M ? j : end[l] / M;
                for (c = 0; c < NN; ++c) LANE(r, NC * (M + 1) + c, l) = noise[l][sample * NN + c];
            }}
            period(s, sn, r, (double)(j * M) * dt, p);
            memcpy(s, sn, sizeof s);
        }}
        memcpy(s_end + g * NS * LANES, s, sizeof s);
    }}
}}
"""


def _cpu_identity() -> str:
    """What -march=native depends on: the machine type and the CPU's model and flags."""
    text = platform.machine() + "\n"
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as handle:
            for line in handle:
                if line.startswith(("model name", "flags", "Features", "CPU part")):
                    text += line
                if line.strip() == "":  # the first processor is enough
                    break
    except OSError:
        pass
    return text


def compiler() -> str | None:
    """The system C compiler ($CC, gcc, cc or clang), or None."""
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")


@dataclass(frozen=True)
class LaneKernel:
    """A compiled lane kernel (:func:`compile_kernel`) and its sizes."""

    function: Any  # ctypes function semiactive_lanes
    library: Any  # the loaded ctypes.CDLL (kept alive)
    lanes: int
    n_s: int
    n_p: int
    steps_per_sample: int
    n_corners: int
    n_noise: int = 0

    def run(self, s0: np.ndarray, p: np.ndarray, roads: Sequence[np.ndarray], last: np.ndarray,
            n_periods: int, noise: Sequence[np.ndarray] | None = None) -> np.ndarray:
        """Final states of every lane group.

        Parameters
        ----------
        s0, p : ndarray, shape (n_groups, n_s, lanes) / (n_groups, n_p, lanes), C order
        roads : sequence of ndarray
            ``n_groups * lanes`` road arrays (rows, n_corners), C-contiguous float64 (may repeat).
        last : ndarray of int64, shape (n_groups * lanes,)
            Last valid road row of every lane.
        n_periods : int
        noise : sequence of ndarray or None
            ``n_groups * lanes`` arrays (n_samples, n_noise), C-contiguous float64, or None
            (the period reads no noise).

        Returns
        -------
        ndarray, shape (n_groups, n_s, lanes)
        """
        n_groups = s0.shape[0]
        if s0.shape != (n_groups, self.n_s, self.lanes) or p.shape != (n_groups, self.n_p, self.lanes):
            raise RuntimeError(f"lane kernel: state {s0.shape} / parameters {p.shape} do not match "
                               f"({self.n_s}, {self.n_p}, {self.lanes} lanes)")
        if len(roads) != n_groups * self.lanes or last.shape != (n_groups * self.lanes,):
            raise RuntimeError("lane kernel: one road and one last row per lane expected")
        for road in roads:
            if road.dtype != np.float64 or not road.flags.c_contiguous or road.ndim != 2 \
                    or road.shape[1] != self.n_corners:
                raise RuntimeError("lane kernel: roads must be C-contiguous float64 (rows, n_corners)")
        s0 = np.ascontiguousarray(s0, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        last = np.ascontiguousarray(last, dtype=np.int64)
        if self.n_noise:
            if noise is None or len(noise) != len(roads):
                raise RuntimeError("lane kernel: one noise array per lane expected")
            for rows, end in zip(noise, last):
                if rows.dtype != np.float64 or not rows.flags.c_contiguous or rows.ndim != 2 \
                        or rows.shape[1] != self.n_noise or rows.shape[0] <= end // self.steps_per_sample:
                    raise RuntimeError("lane kernel: noise arrays must be C-contiguous float64 (samples, n_noise)")
            noise_pointers = (ctypes.c_void_p * len(noise))(*(rows.ctypes.data for rows in noise))
        else:
            noise_pointers = None
        out = np.empty_like(s0)
        pointers = (ctypes.c_void_p * len(roads))(*(road.ctypes.data for road in roads))
        self.function(ctypes.c_longlong(n_groups), ctypes.c_longlong(n_periods), s0.ctypes.data,
                      out.ctypes.data, p.ctypes.data, pointers, last.ctypes.data, noise_pointers)
        return out


def cache_directory() -> Path:
    """Where lane kernels are kept: ``$SEMIACTIVE_CACHE_DIR/lanes`` or ``~/.cache/semiactive/lanes``."""
    root = os.environ.get("SEMIACTIVE_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "semiactive")
    return Path(root) / "lanes"


def compile_kernel(period: ca.Function, *, steps_per_sample: int, dt: float, n_corners: int) -> LaneKernel:
    """Generate, compile (once per source, flags and CPU: cached on disk) and load the lane kernel.

    Raises
    ------
    UnsupportedPeriod
        The period uses an operation the generator does not write.
    RuntimeError
        No C compiler, or compilation failed (with its message).
    """
    lanes = lanes_for(period.sz_w())
    source = generate(period, lanes=lanes, steps_per_sample=steps_per_sample, dt=dt, n_corners=n_corners)
    cc = compiler()
    if cc is None:
        raise RuntimeError("the lane kernel needs a C compiler (gcc, cc or clang on PATH, or $CC); none found")
    digest = hashlib.sha256((source + " ".join(C_FLAGS) + cc + _cpu_identity()).encode()).hexdigest()[:24]
    directory = cache_directory()
    directory.mkdir(parents=True, exist_ok=True)
    library = directory / f"lanes_{digest}.so"
    if not library.exists():
        with tempfile.TemporaryDirectory(dir=directory) as scratch:
            path = Path(scratch, "lanes.c")
            path.write_text(source)
            partial = Path(scratch, "lanes.so")
            process = subprocess.run([cc, *C_FLAGS, "-o", str(partial), str(path), "-lm"],
                                     capture_output=True, text=True)
            if process.returncode != 0:
                raise RuntimeError(f"compiling the lane kernel failed ({cc}):\n{process.stderr[-2000:]}")
            os.replace(partial, library)  # atomic: concurrent runs never load a half-written library
    handle = ctypes.CDLL(str(library))
    function = handle.semiactive_lanes
    function.restype = None
    function.argtypes = [ctypes.c_longlong, ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                         ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    return LaneKernel(function=function, library=handle, lanes=lanes, n_s=period.nnz_in(0), n_p=period.nnz_in(3),
                      steps_per_sample=int(steps_per_sample), n_corners=int(n_corners),
                      n_noise=period.nnz_in(1) - int(n_corners) * (int(steps_per_sample) + 1))
