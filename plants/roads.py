"""Road profiles seen by the wheels: bumps, potholes, steps, ISO 8608 random roads, CSV profiles.

Coordinates
-----------
Every road is a profile in *distance* along each of two tracks (``"left"``,
``"right"``), travelled at a constant ``speed`` [m/s]. Distance ``s = 0`` is
where the front axle stands at ``t = 0``; the front axle is at
``s = speed * t``. A corner whose road input is delayed by ``d`` seconds
(``plant.wheel_delays(speed)``) sees ``profile(speed * (t - d))``: the profile
is evaluated analytically at the delayed time, so delays are exact (no
resampling). Rear axles start at negative ``s``, where the bump, step and
ISO roads are flat (height 0).

Every road object is a frozen dataclass with ``name`` and ``speed`` and the
methods of :class:`Road`: ``profile(distance, track)``, ``height_at(t, track)``
(the height under the front wheel of a track at time ``t``; not ``height``,
which is a bump's field) and ``wheel_displacements(plant, t)``.

Roads here: :class:`CosineBump` (and :meth:`CosineBump.pothole`),
:class:`Step`, :class:`ISO8608Road`, :class:`ProfileRoad` (arrays or
:meth:`ProfileRoad.from_csv`), sums of any of them with
:class:`CompositeRoad`, and :func:`paper_figure5_road` /
:func:`paper_figure9_road`, documented *stand-ins* for the paper's drawn
roads (the paper gives no numbers, so its tables cannot be matched exactly).

Cost: the ISO 8608 sum of sinusoids on a uniform time grid is a chirp
z-transform (three FFTs of ~``n_samples + n_sinusoids`` points, from 160
sinusoids on; the cost hardly grows with the number of sinusoids, which
grows with the road length) or, for fewer sinusoids, angle addition and one
matrix product (cost ``n_samples x n_sinusoids``). Wheels delayed on one
time grid share the chirp.
"""

from __future__ import annotations

import csv
import functools
import math
import os
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from plants.validation import require_finite, require_finite_array, require_nonnegative, require_positive

#: The two road tracks a wheel can run on.
TRACKS = ("left", "right")
#: Which tracks a single road feature lies on.
FEATURE_TRACKS = ("both", "left", "right")

#: ISO 8608 geometric-mean G_d(n0) of each road class [1e-6 m^3] (DESIGN.md §5).
ISO8608_CLASSES: dict[str, float] = {
    "A": 16.0, "B": 64.0, "C": 256.0, "D": 1024.0,
    "E": 4096.0, "F": 16384.0, "G": 65536.0, "H": 262144.0,
}
#: ISO 8608 reference spatial frequency n0 [cycles/m].
ISO8608_N0 = 0.1

# Bound on the number of float64/complex entries held at once when summing sinusoids.
_CHUNK_ENTRIES = 1 << 20
#: From this many sinusoids the chirp z-transform (:func:`_sum_chirp`) is faster than angle addition
#: (measured on 5 s at 10 kHz: ~7.5 ms with its chirp computed, ~4 ms for a further wheel sharing it;
#: angle addition ~0.04 ms a sinusoid).
_CHIRP_MIN_SINUSOIDS = 160
#: Largest grid (plus sinusoids) summed by the chirp z-transform (~100 s at 10 kHz); longer: angle addition.
_CHIRP_MAX_SAMPLES = 1 << 20


def _require_track(track: str) -> str:
    if track not in TRACKS:
        raise ValueError(f"track must be one of {TRACKS}, got {track!r}")
    return track


def _require_feature_track(track: str) -> str:
    if track not in FEATURE_TRACKS:
        raise ValueError(f"track must be one of {FEATURE_TRACKS}, got {track!r}")
    return track


def _require_name(name: Any) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    return name


class Road(ABC):
    """Base class of all roads (subclasses are frozen dataclasses with ``name`` and ``speed`` [m/s]).

    The height under the front wheels at time ``t`` is :meth:`height_at`
    (not ``height``, which is the field of a bump or step).
    """

    @abstractmethod
    def profile(self, distance: np.ndarray, track: str = "left") -> np.ndarray:
        """Road height [m] at ``distance`` [m] along ``track``; output has the shape of ``distance``."""

    def height_at(self, t: np.ndarray | float, track: str = "left") -> np.ndarray:
        """Road height under the front wheel of ``track`` at times ``t`` [s] -> [m], shape of ``t``."""
        _require_track(track)
        times = require_finite_array("t", t)
        return self.profile(self.speed * times, track)

    def wheel_displacements(self, plant: Any, t: np.ndarray) -> np.ndarray:
        """Road displacement under every wheel of ``plant`` at times ``t``.

        Parameters
        ----------
        plant : plant object
            Anything with ``n_corners``, ``wheel_tracks`` (``"left"``/``"right"``
            per corner) and ``wheel_delays(speed)`` [s] per corner.
        t : array_like, shape (n_t,)
            Times [s].

        Returns
        -------
        ndarray, shape (n_t, plant.n_corners)
            Corner ``i`` sees ``profile(speed * (t - delay_i), track_i)`` [m].
        """
        times = require_finite_array("t", t)
        if times.ndim != 1:
            raise ValueError(f"t must be a 1-D array of times, got shape {times.shape}")
        n_corners = int(plant.n_corners)
        delays = np.asarray(plant.wheel_delays(self.speed), dtype=float).reshape(-1)
        tracks = tuple(plant.wheel_tracks)
        if delays.shape != (n_corners,) or len(tracks) != n_corners:
            raise ValueError(f"plant {getattr(plant, 'name', plant)!r}: wheel_delays and wheel_tracks "
                             f"must have one entry per corner ({n_corners})")
        unknown = sorted(set(tracks) - set(TRACKS))
        if unknown:
            raise ValueError(f"plant wheel_tracks must be 'left' or 'right', got {unknown}")
        out = np.empty((times.size, n_corners))
        for track in TRACKS:
            columns = [i for i, tr in enumerate(tracks) if tr == track]
            if columns:
                distance = self.speed * (times[:, None] - delays[columns][None, :])
                out[:, columns] = self.profile(distance, track)
        return out


def _validate_speed(speed: float) -> float:
    return require_positive("speed", speed)


# ---------------------------------------------------------------------------------------
# Discrete features
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CosineBump(Road):
    """A (1 - cos) bump: ``h(s) = height/2 (1 - cos(2 pi (s - position)/length))`` on the bump.

    Parameters
    ----------
    height : float
        Peak height [m], reached at ``position + length/2``; negative for a
        pothole (see :meth:`pothole`).
    length : float
        Length along the road [m], > 0.
    position : float
        Distance of the start of the bump from the front axle at ``t = 0`` [m].
    speed : float
        Vehicle speed [m/s], > 0.
    track : {"both", "left", "right"}
        Track(s) the bump lies on.
    name : str
        Label for results.
    """

    height: float
    length: float
    position: float
    speed: float
    track: str = "both"
    name: str = "cosine_bump"

    def __post_init__(self) -> None:
        object.__setattr__(self, "height", require_finite("height", self.height))
        object.__setattr__(self, "length", require_positive("length", self.length))
        object.__setattr__(self, "position", require_finite("position", self.position))
        object.__setattr__(self, "speed", _validate_speed(self.speed))
        _require_feature_track(self.track)
        _require_name(self.name)

    @classmethod
    def pothole(cls, depth: float, length: float, position: float, speed: float, *,
                track: str = "both", name: str = "pothole") -> CosineBump:
        """A cosine pothole of ``depth`` [m] (> 0): a bump of height ``-depth``."""
        depth = require_positive("depth", depth)
        return cls(height=-depth, length=length, position=position, speed=speed, track=track, name=name)

    def profile(self, distance: np.ndarray, track: str = "left") -> np.ndarray:
        _require_track(track)
        s = np.asarray(distance, dtype=float)
        if self.track not in ("both", track):
            return np.zeros_like(s)
        x = s - self.position
        on = (x >= 0.0) & (x <= self.length)
        out = np.zeros_like(s)
        out[on] = 0.5 * self.height * (1.0 - np.cos((2.0 * np.pi / self.length) * x[on]))  # only on the bump
        return out


@dataclass(frozen=True)
class Step(Road):
    """A step up (or down) of ``height`` at ``position``, optionally smoothed.

    With ``rise_length = 0`` the height jumps at ``s = position`` (the road
    has height ``height`` for ``s >= position``); otherwise it rises along a
    half cosine ``height/2 (1 - cos(pi (s - position)/rise_length))`` over
    ``rise_length`` metres, then stays at ``height``.

    Parameters
    ----------
    height : float
        Step height [m] (negative for a step down).
    position : float
        Distance of the start of the step from the front axle at ``t = 0`` [m].
    speed : float
        Vehicle speed [m/s], > 0.
    rise_length : float
        Length of the smoothed rise [m], >= 0.
    track : {"both", "left", "right"}
        Track(s) the step lies on.
    name : str
        Label for results.
    """

    height: float
    position: float
    speed: float
    rise_length: float = 0.0
    track: str = "both"
    name: str = "step"

    def __post_init__(self) -> None:
        object.__setattr__(self, "height", require_finite("height", self.height))
        object.__setattr__(self, "position", require_finite("position", self.position))
        object.__setattr__(self, "speed", _validate_speed(self.speed))
        object.__setattr__(self, "rise_length", require_nonnegative("rise_length", self.rise_length))
        _require_feature_track(self.track)
        _require_name(self.name)

    def profile(self, distance: np.ndarray, track: str = "left") -> np.ndarray:
        _require_track(track)
        s = np.asarray(distance, dtype=float)
        if self.track not in ("both", track):
            return np.zeros_like(s)
        x = s - self.position
        out = np.where(x >= 0.0, self.height, 0.0)
        if self.rise_length > 0.0:
            rising = (x >= 0.0) & (x < self.rise_length)
            out[rising] = 0.5 * self.height * (1.0 - np.cos((np.pi / self.rise_length) * x[rising]))
        return out


@dataclass(frozen=True)
class CompositeRoad(Road):
    """Sum of road features (bumps, steps, random roads, profiles) travelled at one speed.

    Parameters
    ----------
    features : sequence of Road
        The roads to add; all must have the same ``speed``. Left and right
        tracks differ when features lie on one track only (``track="left"``)
        or a random component has independent tracks.
    name : str
        Label for results.
    """

    features: tuple[Road, ...]
    name: str = "composite"

    def __post_init__(self) -> None:
        features = tuple(self.features) if isinstance(self.features, Sequence) else None
        if not features:
            raise ValueError("features must be a non-empty sequence of roads")
        for i, feature in enumerate(features):
            if not isinstance(feature, Road):
                raise ValueError(f"features[{i}] must be a road object, got {type(feature).__name__}")
        speeds = {feature.speed for feature in features}
        if len(speeds) != 1:
            raise ValueError(f"features must all have the same speed, got {sorted(speeds)} m/s")
        object.__setattr__(self, "features", features)
        _require_name(self.name)

    @property
    def speed(self) -> float:  # type: ignore[override]
        """Common speed of the features [m/s]."""
        return self.features[0].speed

    def profile(self, distance: np.ndarray, track: str = "left") -> np.ndarray:
        _require_track(track)
        s = np.asarray(distance, dtype=float)
        total = np.zeros_like(s)
        for feature in self.features:
            total = total + feature.profile(s, track)
        return total


# ---------------------------------------------------------------------------------------
# ISO 8608 random road
# ---------------------------------------------------------------------------------------
def iso8608_psd(n: np.ndarray | float, gd_n0: float, waviness: float = 2.0) -> np.ndarray:
    """ISO 8608 displacement PSD ``G_d(n) = G_d(n0) (n / n0)^-w`` [m^3].

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    gd_n0 : float
        G_d(n0) [m^3] (SI here; the class table :data:`ISO8608_CLASSES` is in 1e-6 m^3).
    waviness : float
        Exponent w (ISO 8608: 2).
    """
    return gd_n0 * (np.asarray(n, dtype=float) / ISO8608_N0) ** (-waviness)


def _psd_integral(a: np.ndarray, b: np.ndarray, gd_n0: float, waviness: float) -> np.ndarray:
    """Exact integral of :func:`iso8608_psd` over ``[a, b]`` [m^2] (variance in the band)."""
    if waviness == 1.0:
        return gd_n0 * ISO8608_N0 * np.log(b / a)
    p = 1.0 - waviness
    return gd_n0 * ISO8608_N0 ** waviness * (b ** p - a ** p) / p


def _sum_of_sinusoids(distance: np.ndarray, frequencies: np.ndarray, amplitudes: np.ndarray,
                      shared_steps: list[float] | None = None) -> np.ndarray:
    """``Re sum_k amplitudes_k exp(i 2 pi frequencies_k s)`` for every ``s`` (any shape).

    Uniformly spaced samples (every time grid the harness uses) with many
    uniformly spaced frequencies (ISO 8608 bins; :func:`_chirp_applies`) are
    summed by the chirp z-transform (:func:`_sum_chirp`; the columns of a 2-D
    ``distance`` on one time grid share its chirp through ``shared_steps``).
    Other uniform grids are summed by angle addition: the grid is cut into
    blocks, the phase at each block start and the phase increments inside a
    block are computed exactly, and one complex matrix product combines them
    (about 50x faster than evaluating a cosine per sample and sinusoid).
    Other samples are summed directly in chunks. The last two bound memory to
    ~``_CHUNK_ENTRIES`` entries, the chirp to a few arrays of the grid's size.
    """
    s = np.asarray(distance, dtype=float)
    if s.ndim == 2:
        out = np.empty(s.shape)
        steps: list[float] = []  # the chirp steps used so far (columns of one time grid share them)
        for j in range(s.shape[1]):
            out[:, j] = _sum_of_sinusoids(s[:, j], frequencies, amplitudes, steps)
        return out
    flat = s.reshape(-1)
    omega = 2.0 * np.pi * frequencies
    if _is_uniform(flat):
        if _chirp_applies(flat, frequencies):
            step = float((flat[-1] - flat[0]) / (flat.size - 1))
            # wheels delayed on one time grid have steps equal to a few ulps: one chirp for all (the
            # sample positions move by < 1e-13 m on 1e5 samples)
            shared = next((value for value in shared_steps if abs(value - step) <= 4e-16 * abs(step)), None) \
                if shared_steps is not None else None
            if shared is None and shared_steps is not None:
                shared_steps.append(step)
            result = _sum_chirp(float(flat[0]), step, flat.size, frequencies, amplitudes,
                                chirp_step=step if shared is None else shared)
        else:
            result = _sum_uniform(flat, omega, amplitudes)
    else:
        result = _sum_direct(flat, omega, amplitudes)
    return result.reshape(s.shape)


def _is_uniform(s: np.ndarray) -> bool:
    """True if ``s`` is an arithmetic progression to ~1e-12 of its magnitude (phase error < 1e-9 rad)."""
    if s.size < 64:
        return False
    step = (s[-1] - s[0]) / (s.size - 1)
    grid = s[0] + step * np.arange(s.size)
    scale = max(abs(s[0]), abs(s[-1]), 1.0)
    return bool(np.max(np.abs(s - grid)) <= 1e-12 * scale)


def _chirp_applies(s: np.ndarray, frequencies: np.ndarray) -> bool:
    """True if :func:`_sum_chirp` should sum on the uniform grid ``s``: enough sinusoids for it to be
    the faster method, a grid of at most :data:`_CHIRP_MAX_SAMPLES` (its memory is ~``s.size``
    complex entries a few times over), and frequencies uniform enough that taking them as
    ``f_0 + k df`` moves no phase by more than 1e-12 turns (ISO 8608 bins are, to rounding)."""
    count = frequencies.size
    if count < _CHIRP_MIN_SINUSOIDS or s.size + count > _CHIRP_MAX_SAMPLES:
        return False
    df = (frequencies[-1] - frequencies[0]) / (count - 1)
    deviation = np.max(np.abs(frequencies - (frequencies[0] + df * np.arange(count))))
    return bool(deviation * max(abs(s[0]), abs(s[-1])) <= 1e-12)


def _sum_direct(s: np.ndarray, omega: np.ndarray, amplitudes: np.ndarray) -> np.ndarray:
    out = np.empty(s.size)
    cos_amp, sin_amp = amplitudes.real, amplitudes.imag
    rows = max(1, _CHUNK_ENTRIES // max(omega.size, 1))
    for start in range(0, s.size, rows):
        phase = np.outer(s[start:start + rows], omega)
        # Re(a e^{i p}) = Re(a) cos p - Im(a) sin p
        out[start:start + rows] = np.cos(phase) @ cos_amp - np.sin(phase) @ sin_amp
    return out


def _sum_uniform(s: np.ndarray, omega: np.ndarray, amplitudes: np.ndarray) -> np.ndarray:
    n = s.size
    step = (s[-1] - s[0]) / (n - 1)
    block = int(min(512, max(16, math.isqrt(n))))
    n_blocks = -(-n // block)
    offsets = step * np.arange(block)
    starts_all = s[0] + step * block * np.arange(n_blocks)
    out = np.zeros(n_blocks * block)
    # Chunks over frequencies and blocks keep every temporary below ~_CHUNK_ENTRIES entries.
    per_frequencies = max(1, _CHUNK_ENTRIES // block)
    for k0 in range(0, omega.size, per_frequencies):
        w, a = omega[k0:k0 + per_frequencies], amplitudes[k0:k0 + per_frequencies]
        inside = np.exp(1j * np.outer(offsets, w))  # phase increments inside a block, (block, k)
        inside_re, inside_im = np.ascontiguousarray(inside.real), np.ascontiguousarray(inside.imag)
        per_blocks = max(1, _CHUNK_ENTRIES // w.size)
        for b0 in range(0, n_blocks, per_blocks):
            starts = starts_all[b0:b0 + per_blocks]
            weights = a[:, None] * np.exp(1j * np.outer(w, starts))  # amplitude x phase at block start, (k, blocks)
            # Re(inside @ weights) as two real products: half the flops of the complex product
            values = inside_re @ weights.real - inside_im @ weights.imag  # (block, blocks): sample (b0 + b) * block + j is [j, b]
            out[b0 * block:b0 * block + values.size] += values.ravel(order="F")
    return out[:n]


def _turns(x: np.ndarray) -> np.ndarray:
    """``x - floor(x)``: a phase in turns reduced to [0, 1) (exact), so that exp sees a small argument."""
    return x - np.floor(x)


def _half_theta_squared_turns(theta: float, m: np.ndarray) -> np.ndarray:
    """``frac(theta m^2 / 2)`` for integers ``0 <= m < 2^26`` to ~1e-16 turns.

    ``theta m^2 / 2`` reaches ~1e4 turns on a 5 s, 10 kHz grid, where one rounding of the product
    would cost ~1e-12 turns. Split ``alpha = theta / 2`` into a 20-bit head (times ``m^2``, < 2^52:
    exact, then reduced exactly) and the tail (small: its product's rounding is negligible).
    """
    alpha = 0.5 * theta
    if alpha == 0.0:
        return np.zeros(m.shape)
    exponent = 20 - math.frexp(alpha)[1]
    head = math.ldexp(round(math.ldexp(alpha, exponent)), -exponent)
    squares = m.astype(float) ** 2  # exact
    return _turns(head * squares) + (alpha - head) * squares


@functools.lru_cache(maxsize=2)
def _chirp(theta: float, n: int, n_sinusoids: int) -> tuple[np.ndarray, np.ndarray]:
    """Bluestein's chirp ``c_m = exp(i pi theta m^2)`` (m < max(n, K)) and the FFT of the convolution
    kernel ``conj(c_|m|)``, m = -(K - 1) ... n - 1, zero-padded to a fast FFT length (shared by the
    columns and roads of one grid and frequency spacing)."""
    from scipy import fft

    size = fft.next_fast_len(n + n_sinusoids - 1)
    chirp = np.exp(2j * np.pi * _half_theta_squared_turns(theta, np.arange(max(n, n_sinusoids))))
    kernel = np.zeros(size, dtype=complex)
    kernel[:n] = np.conj(chirp[:n])
    if n_sinusoids > 1:
        kernel[size - n_sinusoids + 1:] = np.conj(chirp[1:n_sinusoids][::-1])
    spectrum = fft.fft(kernel)
    for value in (chirp, spectrum):
        value.setflags(write=False)
    return chirp, spectrum


def _sum_chirp(s0: float, step: float, n: int, frequencies: np.ndarray, amplitudes: np.ndarray, *,
               chirp_step: float | None = None) -> np.ndarray:
    """``Re sum_k a_k exp(i 2 pi f_k s_j)`` on ``s_j = s0 + j step`` (j < n) for uniformly spaced
    ``f_k = f_0 + k df``, by the chirp z-transform (Bluestein's algorithm).

    With ``theta = df step``, ``sum_k b_k exp(i 2 pi theta j k)``, ``b_k = a_k exp(i 2 pi k df s0)``, is
    a convolution (``jk = (j^2 + k^2 - (j - k)^2) / 2``) evaluated by three FFTs of ~``n + K`` points
    instead of ``n K`` products: the cost no longer grows with the number of sinusoids. Phases are
    reduced to turns before ``exp`` (:func:`_half_theta_squared_turns`); the result matches direct
    summation to ~1e-13 of the road's RMS (tests/test_roads.py). ``chirp_step`` (default ``step``)
    is the step the three chirps use: a step equal to ``step`` but for rounding lets grids of one
    spacing share :func:`_chirp` (the chirps' phases cancel but for ``2 pi df chirp_step j k``).
    """
    from scipy import fft

    count = frequencies.size
    f0 = float(frequencies[0])
    df = float(frequencies[-1] - frequencies[0]) / (count - 1)
    chirp, spectrum = _chirp(df * (step if chirp_step is None else chirp_step), n, count)
    k = np.arange(count)
    weights = np.zeros(spectrum.size, dtype=complex)
    weights[:count] = amplitudes * np.exp(2j * np.pi * _turns((df * s0) * k)) * chirp[:count]
    convolution = fft.ifft(fft.fft(weights) * spectrum)[:n]
    # exp(i 2 pi f0 s_j) by angle addition over blocks of the grid (j = block q + r): sqrt(n) exponentials
    block = max(1, math.isqrt(n))
    rows = -(-n // block)
    carrier = np.outer(np.exp(2j * np.pi * _turns(f0 * (s0 + step * block * np.arange(rows)))),
                       np.exp(2j * np.pi * (f0 * step) * np.arange(block))).reshape(-1)[:n]
    return (carrier * chirp[:n] * convolution).real


def _raised_cosine_window(s: np.ndarray, length: float, fade: float) -> np.ndarray:
    """1 inside ``[fade, length - fade]``, raised-cosine fades at both ends, 0 outside ``[0, length]``."""
    window = np.array((s >= 0.0) & (s <= length), dtype=float)  # an array even for 0-d s
    if fade > 0.0:
        for distance_in in (s, length - s):  # fade in from 0, fade out towards length
            fading = (distance_in >= 0.0) & (distance_in < fade)
            window[fading] *= 0.5 * (1.0 - np.cos((np.pi / fade) * distance_in[fading]))
    return window


RIGHT_TRACK_MODELS = ("identical", "independent", "coherent")

#: Most sinusoids of an ISO 8608 road (each track holds one complex amplitude per sinusoid, and every
#: profile sample sums them all): 1e5 covers a 35 km road at the default band and bin width.
MAX_SINUSOIDS = 100_000


@dataclass(frozen=True)
class ISO8608Road(Road):
    """ISO 8608 random road by superposition of sinusoids with random phases.

    Each track is ``h(s) = sum_k A_k cos(2 pi n_k s + phi_k)`` with the
    frequency band ``[n_min, n_max]`` cut into equal bins of centre ``n_k``
    and ``A_k = sqrt(2 * integral of G_d over bin k)`` (the exact integral, so
    the variance in every bin is exactly that of ISO 8608's ``G_d``); the
    phases are uniform in ``[0, 2 pi)`` from ``numpy.random.default_rng(seed)``.
    The rough section is ``[0, length]`` metres with raised-cosine fades of
    ``fade_length`` at both ends (so the vehicle rolls onto it without a
    step); the road is flat (0) outside.

    Parameters
    ----------
    road_class : {"A", ..., "H"} or None
        ISO 8608 class; its geometric-mean ``G_d(n0)`` is used
        (:data:`ISO8608_CLASSES`). Give exactly one of ``road_class``, ``gd_n0``.
    length : float
        Length of the rough section [m], > 0.
    speed : float
        Vehicle speed [m/s], > 0.
    seed : int
        Seed of the phases (>= 0); the same seed gives the same road.
    gd_n0 : float or None
        Explicit ``G_d(n0)`` in **1e-6 m^3** (the unit of the ISO 8608 table:
        class B is 64), > 0.
    n_min, n_max : float
        Spatial frequency band [cycles/m]; default 0.011-2.83, the band
        ISO 8608 classifies (wavelengths 91 m to 0.35 m).
    n_sinusoids : int or None
        Number of sinusoids (frequency bins). Default: enough for a bin
        width <= 1/length, so the profile does not repeat within the road.
    waviness : float
        Exponent w of ``(n/n0)^-w``; ISO 8608 uses 2.
    right_track : {"identical", "independent", "coherent"}
        The right track equals the left, is an independent realization with
        the same PSD, or is a mixture ``gamma(n) left + sqrt(1 - gamma^2)
        independent`` with coherence ``gamma(n) = exp(-n * coherence_length)``
        (an exponential model: long waves are common to both tracks, short
        ones are not; ISO 8608 gives no coherence). The left track does not
        depend on this choice.
    coherence_length : float
        Length scale of the coherence model [m], > 0 (default 2 m, the
        paper's track width).
    fade_length : float
        Length of each raised-cosine fade [m], >= 0, at most ``length / 2``.
    name : str or None
        Label; default ``"iso8608_<class>"``.
    """

    road_class: str | None = None
    length: float = 100.0
    speed: float = 20.0
    seed: int = 0
    gd_n0: float | None = None
    n_min: float = 0.011
    n_max: float = 2.83
    n_sinusoids: int | None = None
    waviness: float = 2.0
    right_track: str = "identical"
    coherence_length: float = 2.0
    fade_length: float = 2.0
    name: str | None = None
    # Derived from the fields above (so equality and hashing use the parameters only).
    _frequencies: np.ndarray = field(init=False, repr=False, compare=False)
    _left: np.ndarray = field(init=False, repr=False, compare=False)
    _right: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = lambda key, value: object.__setattr__(self, key, value)  # noqa: E731 (frozen dataclass)
        if (self.road_class is None) == (self.gd_n0 is None):
            raise ValueError("give exactly one of road_class (ISO 8608 class 'A'..'H') and gd_n0 [1e-6 m^3]")
        if self.road_class is not None:
            key = self.road_class.upper() if isinstance(self.road_class, str) else None
            if key not in ISO8608_CLASSES:
                raise ValueError(f"road_class must be one of {', '.join(ISO8608_CLASSES)}; got {self.road_class!r}")
            set_("road_class", key)
        else:
            set_("gd_n0", require_positive("gd_n0", self.gd_n0))
        set_("length", require_positive("length", self.length))
        set_("speed", _validate_speed(self.speed))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        set_("n_min", require_positive("n_min", self.n_min))
        set_("n_max", require_positive("n_max", self.n_max))
        if self.n_max <= self.n_min:
            raise ValueError(f"n_max must be > n_min, got n_min={self.n_min}, n_max={self.n_max}")
        if self.n_sinusoids is not None:
            if isinstance(self.n_sinusoids, bool) or not isinstance(self.n_sinusoids, (int, np.integer)) \
                    or self.n_sinusoids < 1:
                raise ValueError(f"n_sinusoids must be a positive integer or None, got {self.n_sinusoids!r}")
        set_("waviness", require_positive("waviness", self.waviness))
        if self.right_track not in RIGHT_TRACK_MODELS:
            raise ValueError(f"right_track must be one of {RIGHT_TRACK_MODELS}, got {self.right_track!r}")
        set_("coherence_length", require_positive("coherence_length", self.coherence_length))
        set_("fade_length", require_nonnegative("fade_length", self.fade_length))
        if 2.0 * self.fade_length > self.length:
            raise ValueError(f"fade_length must be <= length / 2, got fade_length={self.fade_length}, "
                             f"length={self.length}")
        if self.name is None:
            set_("name", f"iso8608_{self.road_class or 'custom'}")
        _require_name(self.name)

        count = int(self.n_sinusoids) if self.n_sinusoids is not None \
            else max(1, math.ceil((self.n_max - self.n_min) * self.length - 1e-9))
        if count > MAX_SINUSOIDS:  # checked before the arrays are allocated
            field_name = "n_sinusoids" if self.n_sinusoids is not None else "length"
            raise ValueError(f"{field_name}: the road would need {count:,} sinusoids, more than the limit of "
                             f"{MAX_SINUSOIDS:,} (default count = (n_max - n_min) * length); "
                             + ("give fewer n_sinusoids" if field_name == "n_sinusoids"
                                else "shorten length or narrow [n_min, n_max]"))
        edges = np.linspace(self.n_min, self.n_max, count + 1)
        frequencies = 0.5 * (edges[:-1] + edges[1:])
        amplitude = np.sqrt(2.0 * _psd_integral(edges[:-1], edges[1:], self.gd_n0_si, self.waviness))
        rng = np.random.default_rng(int(self.seed))
        phase_left = rng.uniform(0.0, 2.0 * np.pi, count)   # drawn first: left does not depend on right_track
        phase_right = rng.uniform(0.0, 2.0 * np.pi, count)
        left = amplitude * np.exp(1j * phase_left)
        gamma = {"identical": np.ones(count), "independent": np.zeros(count),
                 "coherent": np.exp(-frequencies * self.coherence_length)}[self.right_track]
        right = gamma * left + np.sqrt(1.0 - gamma ** 2) * amplitude * np.exp(1j * phase_right)
        for key, value in (("_frequencies", frequencies), ("_left", left), ("_right", right)):
            value.setflags(write=False)
            set_(key, value)

    @property
    def gd_n0_si(self) -> float:
        """G_d(n0) in SI units [m^3]."""
        micro = ISO8608_CLASSES[self.road_class] if self.road_class is not None else self.gd_n0
        return micro * 1e-6

    @property
    def frequencies(self) -> np.ndarray:
        """Spatial frequencies of the sinusoids [cycles/m], shape (n_sinusoids,)."""
        return self._frequencies

    def psd(self, n: np.ndarray | float) -> np.ndarray:
        """Target ISO 8608 displacement PSD ``G_d(n)`` [m^3] (one-sided, per cycle/m)."""
        return iso8608_psd(n, self.gd_n0_si, self.waviness)

    @property
    def rms(self) -> float:
        """RMS height [m] of the left track's sinusoids, ``sqrt(sum A_k^2 / 2)`` (the integral of G_d over the band).

        The right track has the same value unless ``right_track="coherent"``
        (whose mixed amplitudes match it only on average). A sample of the
        profile over a finite stretch has an RMS near this value.
        """
        return float(np.sqrt(0.5 * np.sum(np.abs(self._left) ** 2)))

    def profile(self, distance: np.ndarray, track: str = "left") -> np.ndarray:
        _require_track(track)
        s = np.asarray(distance, dtype=float)
        amplitudes = self._left if track == "left" else self._right
        return _raised_cosine_window(s, self.length, self.fade_length) * \
            _sum_of_sinusoids(s, self._frequencies, amplitudes)


# ---------------------------------------------------------------------------------------
# Tabulated profile (user CSV)
# ---------------------------------------------------------------------------------------
# Header names (normalised: lower case, unit removed, spaces and hyphens as "_") -> role. ``x_r`` and
# ``z_r`` are the road input of the plants; ``x`` alone is the usual name of the longitudinal position.
_ABSCISSA_NAMES = {"time": "time", "t": "time",
                   **{name: "distance" for name in ("distance", "s", "x", "position", "station", "chainage")}}
_LEFT_NAMES = ("height", "height_left", "left", "z", "z_r", "zr", "x_r", "xr", "z_left", "z_r_left", "x_r_left",
               "elevation", "road_height", "profile", "left_height")
_RIGHT_NAMES = ("height_right", "right", "z_right", "z_r_right", "x_r_right", "right_height")
#: Units accepted in a header (``height [mm]``) -> factor to SI; a column without a unit is in SI.
_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3}
_TIME_UNITS = {"s": 1.0, "ms": 1e-3}
#: Roles a road entry can name a column for (``columns: {distance: "x [m]", left: "z_l"}``).
CSV_COLUMN_ROLES = ("time", "distance", "left", "right")


def _normalise_header(name: str) -> str:
    """``" Height [m] "`` -> ``"height"``; ``"height-right (m)"`` -> ``"height_right"``."""
    text = name.strip().lower()
    for opener in ("[", "("):
        if opener in text:
            text = text[:text.index(opener)]
    return "_".join(text.replace("-", " ").replace("_", " ").split())


def _header_unit(name: str) -> str | None:
    """The unit in brackets or parentheses of a header (``"height [mm]"`` -> ``"mm"``), or None."""
    for opener, closer in (("[", "]"), ("(", ")")):
        if opener in name and closer in name[name.index(opener):]:
            start = name.index(opener) + 1
            return name[start:name.index(closer, start)].strip()
    return None


def _unit_factor(path: Path, line: int, header: str, role: str) -> float:
    unit = _header_unit(header)
    if unit is None or unit == "":
        return 1.0
    units = _TIME_UNITS if role == "time" else _LENGTH_UNITS
    if unit not in units:
        raise ValueError(f"{path}: line {line}: column {header.strip()!r}: unknown unit {unit!r} for a {role} "
                         f"column; expected one of {', '.join(units)}")
    return units[unit]


def _header_roles(path: Path, line: int, header: list[str], columns: dict[str, str] | None) -> dict[str, int]:
    """Column index of each role ("abscissa" and its kind, "left", "right") from the header row."""
    found: dict[str, int] = {}
    kind = None
    if columns is not None:
        unknown = sorted(set(columns) - set(CSV_COLUMN_ROLES))
        if unknown:
            raise ValueError(f"columns: unknown role {unknown[0]!r}; expected some of {', '.join(CSV_COLUMN_ROLES)}")
        if ("time" in columns) == ("distance" in columns):
            raise ValueError("columns: name exactly one of 'time' and 'distance'")
        if "left" not in columns:
            raise ValueError("columns: 'left' (the height column) is required")
        stripped = [cell.strip().lower() for cell in header]
        for role, wanted in columns.items():
            if not isinstance(wanted, str) or not wanted.strip():
                raise ValueError(f"columns.{role}: must be a header name, got {wanted!r}")
            matches = [i for i, cell in enumerate(stripped) if cell == wanted.strip().lower()]
            if len(matches) != 1:
                raise ValueError(f"{path}: line {line}: columns.{role}: "
                                 + (f"no column {wanted!r}" if not matches else f"{len(matches)} columns {wanted!r}")
                                 + f" in the header {header}")
            key = "abscissa" if role in ("time", "distance") else role
            found[key] = matches[0]
            if key == "abscissa":
                kind = role
        found["kind"] = kind  # type: ignore[assignment]
        return found
    for index, raw in enumerate(header):
        normalised = _normalise_header(raw)
        if normalised in _ABSCISSA_NAMES:
            if "abscissa" in found:
                raise ValueError(f"{path}: line {line}: more than one time/distance column "
                                 f"({header[found['abscissa']]!r} and {raw!r}); name one with the road's "
                                 f"columns: {{time: ...}} or {{distance: ...}}")
            found["abscissa"] = index
            kind = _ABSCISSA_NAMES[normalised]
            continue
        if normalised in _LEFT_NAMES:
            role = "left"
        elif normalised in _RIGHT_NAMES:
            role = "right"
        else:
            raise ValueError(f"{path}: line {line}: unknown column {raw!r}; expected 'time' or 'distance' "
                             f"(or t, s, x), 'height' (or z, z_r, x_r, left), optionally 'height_right' (or "
                             f"right, z_right); or name the columns in the road entry (columns: {{distance: ..., "
                             f"left: ...}})")
        if role in found:
            raise ValueError(f"{path}: line {line}: two {role} height columns ({header[found[role]]!r} and "
                             f"{raw!r}); name the one to use with the road's columns: {{{role}: ...}}")
        found[role] = index
    if "abscissa" not in found:
        raise ValueError(f"{path}: line {line}: missing a 'time' [s] or 'distance' [m] column (header: {header})")
    if "left" not in found:
        raise ValueError(f"{path}: line {line}: missing a 'height' [m] column (header: {header})")
    found["kind"] = kind  # type: ignore[assignment]
    return found


@dataclass(frozen=True, eq=False)
class ProfileRoad(Road):
    """A tabulated road profile, linearly interpolated.

    Outside the tabulated distances the first / last height is held (the
    road is flat there, at the height it starts / ends with).

    Parameters
    ----------
    distance : array_like, shape (n,)
        Distances [m], strictly increasing, n >= 2; ``0`` is where the front
        axle stands at ``t = 0``.
    left : array_like, shape (n,)
        Left-track heights [m].
    speed : float
        Vehicle speed [m/s], > 0.
    right : array_like, shape (n,), or None
        Right-track heights [m]; None for the same as the left.
    name : str
        Label for results.
    """

    distance: np.ndarray
    left: np.ndarray
    speed: float
    right: np.ndarray | None = None
    name: str = "profile"

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _validate_speed(self.speed))
        distance = require_finite_array("distance", self.distance)
        if distance.ndim != 1 or distance.size < 2:
            raise ValueError(f"distance must be a 1-D array of at least 2 values, got shape {distance.shape}")
        bad = np.flatnonzero(np.diff(distance) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(f"distance must be strictly increasing: distance[{i}] = {distance[i]!r} "
                             f"<= distance[{i - 1}] = {distance[i - 1]!r}")
        arrays = {"distance": distance}
        for key in ("left", "right"):
            value = getattr(self, key)
            if value is None:
                continue
            heights = require_finite_array(key, value)
            if heights.shape != distance.shape:
                raise ValueError(f"{key} must have the shape of distance {distance.shape}, got {heights.shape}")
            arrays[key] = heights
        for key, value in arrays.items():
            value = value.copy()
            value.setflags(write=False)
            object.__setattr__(self, key, value)
        _require_name(self.name)

    def profile(self, distance: np.ndarray, track: str = "left") -> np.ndarray:
        _require_track(track)
        heights = self.right if (track == "right" and self.right is not None) else self.left
        return np.interp(np.asarray(distance, dtype=float), self.distance, heights)

    @classmethod
    def from_csv(cls, path: str | os.PathLike, speed: float, *, name: str | None = None,
                 delimiter: str = ",", columns: dict[str, str] | None = None) -> ProfileRoad:
        """Read a profile from a CSV file with a header row.

        Columns (header names are case-insensitive): exactly one abscissa,
        ``time`` (or ``t``) [s] -- the time at which the front axle passes,
        converted to distance ``speed * time`` -- or ``distance`` (or ``s``,
        ``x``, ``position``, ``station``, ``chainage``) [m]; the left height
        ``height`` (or ``z``, ``z_r``, ``x_r``, ``left``, ``height_left``,
        ``elevation``, ``profile``...) [m]; optionally the right height
        ``height_right`` (or ``right``, ``z_right``...) [m]. A unit in
        brackets or parentheses is applied: ``m``, ``cm``, ``mm``, ``km`` for
        lengths, ``s``, ``ms`` for time (``height [mm]``); any other unit is
        an error. Blank lines and lines starting with ``#`` are skipped.

        With ``columns`` (role -> header name: ``time`` or ``distance``,
        ``left``, optionally ``right``) the named columns are used and every
        other column is ignored; without it any unrecognised column is an
        error.

        The file is streamed row by row into typed arrays (8 bytes per value),
        so memory stays near the size of the numbers, not of the text.

        Raises
        ------
        ValueError
            Naming the file and the line / column for a missing, unknown or
            ambiguous column, an unknown unit, a non-numeric or non-finite
            value, a row with the wrong number of fields, a non-increasing
            abscissa, or fewer than 2 rows; a folder or unreadable path; a
            delimiter that is not one character.
        """
        import array

        path = Path(path)
        speed = _validate_speed(speed)
        if not isinstance(delimiter, str) or len(delimiter) != 1 or delimiter in "\r\n\"":
            raise ValueError(f"delimiter must be one character (not a quote or a newline), got {delimiter!r}")
        if path.is_dir():
            raise ValueError(f"{path}: is a folder, not a CSV file")
        try:
            handle = path.open(newline="", encoding="utf-8-sig")
        except OSError as error:
            raise ValueError(f"{path}: cannot read the file ({error.strerror or error})") from None
        with handle:
            reader = csv.reader(handle, delimiter=delimiter)
            line = 0

            def rows():
                nonlocal line
                try:
                    for row in reader:
                        line = reader.line_num
                        if row and any(cell.strip() for cell in row) and not row[0].lstrip().startswith("#"):
                            yield row
                except OSError as error:
                    raise ValueError(f"{path}: cannot read the file ({error.strerror or error})") from None
                except (UnicodeDecodeError, csv.Error) as error:
                    raise ValueError(f"{path}: line {reader.line_num}: not a readable CSV file ({error})") from None

            stream = rows()
            header = next(stream, None)
            if header is None:
                raise ValueError(f"{path}: the file is empty (expected a header row and at least 2 data rows)")
            header_line = line
            roles = _header_roles(path, header_line, header, columns)
            kind = roles.pop("kind")
            used = sorted(roles.items(), key=lambda item: item[1])
            factors = {role: _unit_factor(path, header_line, header[index],
                                          kind if role == "abscissa" else "length") for role, index in used}
            values = {role: array.array("d") for role, _ in used}
            previous = -math.inf
            count = 0
            for row in stream:
                if len(row) != len(header):
                    raise ValueError(f"{path}: line {line}: {len(row)} fields, but the header has {len(header)}")
                for role, index in used:
                    cell = row[index]
                    try:
                        number = float(cell)
                    except ValueError:
                        raise ValueError(f"{path}: line {line}, column {header[index].strip()!r}: "
                                         f"{cell.strip()!r} is not a number") from None
                    if not math.isfinite(number):
                        raise ValueError(f"{path}: line {line}, column {header[index].strip()!r}: "
                                         f"{cell.strip()!r} is not a finite number")
                    if role == "abscissa":
                        if number <= previous:
                            raise ValueError(f"{path}: line {line}, column {header[index].strip()!r}: "
                                             f"{number!r} is not greater than the previous value {previous!r} "
                                             f"({kind} must be strictly increasing)")
                        previous = number
                    values[role].append(number)
                count += 1
        if count < 2:
            raise ValueError(f"{path}: needs at least 2 data rows, found {count}")
        arrays = {role: np.frombuffer(data, dtype=float) * factors[role] if factors[role] != 1.0
                  else np.frombuffer(data, dtype=float) for role, data in values.items()}
        distance = speed * arrays["abscissa"] if kind == "time" else arrays["abscissa"]
        return cls(distance=distance, left=arrays["left"], speed=speed, right=arrays.get("right"),
                   name=name if name is not None else path.stem)

    def to_csv(self, path: str | os.PathLike, *, abscissa: str = "distance") -> None:
        """Write the profile as CSV (header ``distance [m]`` or ``time [s]``, heights [m]), atomically.

        Values are written as Python's shortest round-trip representation,
        so :meth:`from_csv` reads back exactly the same numbers.
        """
        if abscissa not in ("distance", "time"):
            raise ValueError(f"abscissa must be 'distance' or 'time', got {abscissa!r}")
        path = Path(path)
        x = self.distance if abscissa == "distance" else self.distance / self.speed
        header = ["distance [m]" if abscissa == "distance" else "time [s]", "height_left [m]"]
        columns = [x, self.left]
        if self.right is not None:
            header.append("height_right [m]")
            columns.append(self.right)
        descriptor, temporary = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".",
                                                 prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(descriptor, "w", newline="", encoding="utf-8") as handle:
                writer = csv.writer(handle)
                writer.writerow(header)
                for row in zip(*columns, strict=True):
                    writer.writerow([repr(float(v)) for v in row])
            os.replace(temporary, path)
        except BaseException:
            if os.path.exists(temporary):
                os.unlink(temporary)
            raise


__all__ = [
    "CompositeRoad", "CosineBump", "FEATURE_TRACKS", "ISO8608Road", "ISO8608_CLASSES", "ISO8608_N0",
    "PAPER_STAND_IN_SPEED", "ProfileRoad", "Road", "Step", "TRACKS", "iso8608_psd", "paper_figure5_road",
    "paper_figure9_road",
]


# ---------------------------------------------------------------------------------------
# Stand-ins for the paper's roads
# ---------------------------------------------------------------------------------------
#: Speed of the stand-in roads [m/s] (36 km/h; the paper gives no speed).
PAPER_STAND_IN_SPEED = 10.0


def paper_figure5_road(speed: float = PAPER_STAND_IN_SPEED) -> CompositeRoad:
    """Stand-in for the paper's Figure 5 road (the 5 s quarter-car run). NOT the paper's road.

    The paper only draws its road profile; no numbers are given, so the
    values of its Table 1 cannot be matched exactly with this road (rankings
    and relative gaps between controllers are what a stand-in can reproduce).
    The stand-in is, along 50 m travelled in 5 s at 10 m/s:

    * an 18 cm, 3 m cosine bump at 5 m (front wheel on it at t = 0.5-0.8 s),
    * a 12 cm, 1.5 m cosine pothole at 17 m,
    * a 14 cm, 1 m cosine bump at 28 m,
    * a 7 cm step up at 37 m and back down at 44 m (0.5 m half-cosine rises),
    * a light ISO 8608 class C random component (seed 5) on 0-55 m.

    One number was calibrated: the overall height scale, so that the paper's
    passive quarter car (5000 N s/m) has an RMS sprung acceleration of the
    order of Table 1's passive value (5.5 m/s^2); see ``tests/test_roads.py``
    for the value this road gives.

    Parameters
    ----------
    speed : float
        Vehicle speed [m/s]; the features stay at the same distances.
    """
    v = _validate_speed(speed)
    return CompositeRoad((
        CosineBump(0.18, 3.0, 5.0, v, name="bump_18cm"),
        CosineBump.pothole(0.12, 1.5, 17.0, v, name="pothole_12cm"),
        CosineBump(0.14, 1.0, 28.0, v, name="bump_14cm"),
        Step(0.07, 37.0, v, rise_length=0.5, name="step_up_7cm"),
        Step(-0.07, 44.0, v, rise_length=0.5, name="step_down_7cm"),
        ISO8608Road("C", length=55.0, speed=v, seed=5, name="iso8608_C_light"),
    ), name="paper_figure5_stand_in")


def paper_figure9_road(speed: float = PAPER_STAND_IN_SPEED) -> CompositeRoad:
    """Stand-in for the paper's Figure 9 left/right roads (the 5 s 6-axle run). NOT the paper's road.

    The paper only draws the two profiles; no numbers are given, so the
    values of its Table 2 cannot be matched exactly with this road. Left and
    right differ so that roll (and, through the axle delays, pitch) is
    excited. Along 50 m travelled in 5 s at 10 m/s:

    * left only: a 6 cm, 3 m bump at 5 m and a 4 cm, 1 m pothole at 31 m,
    * right only: a 4 cm, 1.5 m pothole at 12 m and a 5 cm, 2 m bump at 38 m,
    * both tracks: a 5 cm, 2 m bump at 22 m,
    * an ISO 8608 class B random component (seed 9) on 0-55 m whose right
      track is coherent with the left (``right_track="coherent"``).

    The heights were chosen so that the paper's 6-axle vehicle with passive
    5000 N s/m dampers has an RMS CG acceleration of the order of Table 2's
    passive value (0.92 m/s^2); see ``tests/test_roads.py``.

    Parameters
    ----------
    speed : float
        Vehicle speed [m/s]; the features stay at the same distances.
    """
    v = _validate_speed(speed)
    return CompositeRoad((
        CosineBump(0.06, 3.0, 5.0, v, track="left", name="left_bump_6cm"),
        CosineBump.pothole(0.04, 1.5, 12.0, v, track="right", name="right_pothole_4cm"),
        CosineBump(0.05, 2.0, 22.0, v, name="bump_5cm"),
        CosineBump.pothole(0.04, 1.0, 31.0, v, track="left", name="left_pothole_4cm"),
        CosineBump(0.05, 2.0, 38.0, v, track="right", name="right_bump_5cm"),
        ISO8608Road("B", length=55.0, speed=v, seed=9, right_track="coherent", name="iso8608_B_coherent"),
    ), name="paper_figure9_stand_in")
