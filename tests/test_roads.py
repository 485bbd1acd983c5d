"""Tests of plants.roads: features, delays, ISO 8608 spectra, CSV profiles, paper stand-ins."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import pytest
from scipy import signal

from plants import MultiAxleVehicle, QuarterCar
from plants.roads import (ISO8608_CLASSES, CompositeRoad, CosineBump, ISO8608Road, ProfileRoad, Step,
                          _psd_integral, _sum_direct, paper_figure5_road, paper_figure9_road)


@dataclass(frozen=True)
class FakePlant:
    """Minimal plant protocol: three corners with known delays and tracks."""

    delays: tuple[float, ...] = (0.0, 0.137, 0.35)
    wheel_tracks: tuple[str, ...] = ("left", "right", "left")
    name: str = "fake"

    @property
    def n_corners(self) -> int:
        return len(self.delays)

    def wheel_delays(self, speed: float) -> np.ndarray:
        return np.array(self.delays)


def _bump_formula(s, height, length, position):
    """The cosine bump written independently of the class."""
    x = np.asarray(s) - position
    out = 0.5 * height * (1.0 - np.cos(2.0 * np.pi * x / length))
    return np.where((x >= 0) & (x <= length), out, 0.0)


# -- features ---------------------------------------------------------------------------------
def test_cosine_bump_peak_and_length():
    bump = CosineBump(height=0.05, length=2.0, position=3.0, speed=10.0)
    s = np.linspace(0.0, 8.0, 80001)  # 0.1 mm spacing
    h = bump.profile(s)
    assert h.max() == pytest.approx(0.05, rel=1e-12)
    assert s[np.argmax(h)] == pytest.approx(4.0, abs=1e-4)       # peak at position + length / 2
    support = s[h > 0.0]
    assert support[0] == pytest.approx(3.0, abs=2e-4) and support[-1] == pytest.approx(5.0, abs=2e-4)
    assert np.all(h[(s < 3.0) | (s > 5.0)] == 0.0)
    # in time: the front wheel passes the peak at t = 4 m / 10 m/s
    assert bump.height_at(np.array([0.4]))[0] == pytest.approx(0.05, rel=1e-12)


def test_pothole_is_negative_bump():
    pothole = CosineBump.pothole(0.03, 1.0, 5.0, speed=8.0)
    assert pothole.height == -0.03
    assert pothole.profile(np.array([5.5]))[0] == pytest.approx(-0.03, rel=1e-12)
    with pytest.raises(ValueError, match="depth"):
        CosineBump.pothole(-0.03, 1.0, 5.0, speed=8.0)


def test_step_sharp_and_smoothed():
    sharp = Step(height=0.02, position=1.0, speed=5.0)
    np.testing.assert_array_equal(sharp.profile(np.array([0.999, 1.0, 50.0])), [0.0, 0.02, 0.02])
    smooth = Step(height=-0.04, position=2.0, speed=5.0, rise_length=0.5)
    np.testing.assert_allclose(smooth.profile(np.array([1.9, 2.0, 2.25, 2.5, 9.0])),
                               [0.0, 0.0, -0.02, -0.04, -0.04], atol=1e-15)


def test_composite_sums_features_and_separates_tracks():
    v = 10.0
    left_bump = CosineBump(0.05, 2.0, 3.0, v, track="left")
    both_step = Step(0.01, 6.0, v, rise_length=1.0)
    road = CompositeRoad([left_bump, both_step])
    s = np.linspace(-2.0, 10.0, 1201)
    np.testing.assert_allclose(road.profile(s, "left"), left_bump.profile(s) + both_step.profile(s), atol=1e-16)
    np.testing.assert_allclose(road.profile(s, "right"), both_step.profile(s), atol=1e-16)
    assert road.speed == v
    with pytest.raises(ValueError, match="speed"):
        CompositeRoad([left_bump, Step(0.01, 6.0, 12.0)])
    with pytest.raises(ValueError, match="features"):
        CompositeRoad([])
    with pytest.raises(ValueError, match="features"):
        CompositeRoad([left_bump, 3.0])


@pytest.mark.parametrize("make, field", [
    (lambda: CosineBump(0.05, -1.0, 0.0, 10.0), "length"),
    (lambda: CosineBump(float("nan"), 1.0, 0.0, 10.0), "height"),
    (lambda: CosineBump(0.05, 1.0, float("nan"), 10.0), "position"),
    (lambda: CosineBump(0.05, 1.0, 0.0, 0.0), "speed"),
    (lambda: CosineBump(0.05, 1.0, 0.0, 10.0, track="middle"), "track"),
    (lambda: Step(0.05, 1.0, -3.0), "speed"),
    (lambda: Step(0.05, 1.0, 3.0, rise_length=-1.0), "rise_length"),
    (lambda: Step(float("nan"), 1.0, 3.0), "height"),
    (lambda: ISO8608Road("A", length=-10.0, speed=10.0), "length"),
    (lambda: ISO8608Road("A", length=10.0, speed=float("nan")), "speed"),
    (lambda: ISO8608Road("A", length=10.0, speed=0.0), "speed"),
    (lambda: ISO8608Road("A", length=10.0, speed=10.0, seed=-1), "seed"),
    (lambda: ISO8608Road("A", length=10.0, speed=10.0, n_min=0.5, n_max=0.4), "n_max"),
    (lambda: ISO8608Road("A", length=10.0, speed=10.0, n_sinusoids=0), "n_sinusoids"),
    (lambda: ISO8608Road("A", length=10.0, speed=10.0, fade_length=6.0), "fade_length"),
    (lambda: ISO8608Road("A", length=10.0, speed=10.0, right_track="mirror"), "right_track"),
    (lambda: ISO8608Road(gd_n0=float("nan"), length=10.0, speed=10.0), "gd_n0"),
    (lambda: ISO8608Road(length=10.0, speed=10.0), "road_class"),
    (lambda: ISO8608Road("B", gd_n0=64.0, length=10.0, speed=10.0), "road_class"),
    (lambda: ProfileRoad([0.0, 1.0], [0.0, float("nan")], speed=1.0), "left"),
    (lambda: ProfileRoad([0.0, 0.0], [0.0, 0.0], speed=1.0), "distance"),
    (lambda: ProfileRoad([0.0, 1.0], [0.0, 0.0], speed=-1.0), "speed"),
    (lambda: ProfileRoad([0.0, 1.0, 2.0], [0.0, 0.0], speed=1.0), "left"),
])
def test_bad_road_parameters_name_the_field(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_unknown_road_class_lists_the_valid_ones():
    with pytest.raises(ValueError, match="road_class must be one of A, B, C, D, E, F, G, H; got 'Z'"):
        ISO8608Road("Z", length=10.0, speed=10.0)
    assert ISO8608Road("c", length=10.0, speed=10.0).road_class == "C"


# -- delays -------------------------------------------------------------------------------
def test_each_corner_sees_its_track_delayed_exactly():
    v = 12.0
    road = CompositeRoad([CosineBump(0.05, 1.5, 2.0, v, track="left"), CosineBump(-0.02, 1.0, 2.5, v, track="right")])
    plant = FakePlant()
    t = np.linspace(0.0, 1.0, 1001)
    xr = road.wheel_displacements(plant, t)
    assert xr.shape == (1001, 3)
    for i, (delay, track) in enumerate(zip(plant.delays, plant.wheel_tracks, strict=True)):
        s = v * (t - delay)  # analytic: the front profile at the delayed time
        expected = _bump_formula(s, 0.05, 1.5, 2.0) if track == "left" else _bump_formula(s, -0.02, 1.0, 2.5)
        np.testing.assert_allclose(xr[:, i], expected, rtol=0, atol=1e-15)
    assert np.all(xr[t < plant.delays[2], 2] == 0.0)  # the rear wheel is on flat road before reaching the bump


def test_random_road_delays_are_exact_not_resampled():
    v = 15.0
    road = ISO8608Road("D", length=40.0, speed=v, seed=3, n_sinusoids=40, right_track="independent",
                       fade_length=0.0)
    plant = FakePlant()
    t = np.linspace(0.0, 2.0, 20001)
    xr = road.wheel_displacements(plant, t)
    amplitudes = {"left": road._left, "right": road._right}
    for i, (delay, track) in enumerate(zip(plant.delays, plant.wheel_tracks, strict=True)):
        s = v * (t - delay)
        a = amplitudes[track]
        phase = 2.0 * np.pi * np.outer(s, road.frequencies)
        direct = (np.abs(a) * np.cos(phase + np.angle(a))).sum(axis=1)  # sum_k A_k cos(2 pi n_k s + phi_k)
        expected = np.where((s >= 0.0) & (s <= 40.0), direct, 0.0)
        np.testing.assert_allclose(xr[:, i], expected, rtol=0, atol=1e-12)


def test_six_axle_rear_wheel_is_front_wheel_shifted():
    # Paper §IV.B: axle 6 is 3.6 m behind axle 1; at 10 m/s that is 0.36 s = 360 samples of 1 ms.
    vehicle = MultiAxleVehicle.paper_six_axle()
    road = paper_figure9_road(speed=10.0)
    t = np.arange(5001) * 1e-3
    xr = road.wheel_displacements(vehicle, t)
    corners = list(vehicle.corners)
    shift = 360
    for track in ("L", "R"):
        front, rear = xr[:, corners.index(f"1{track}")], xr[:, corners.index(f"6{track}")]
        np.testing.assert_allclose(rear[shift:], front[:-shift], rtol=0, atol=1e-11)
    assert not np.allclose(xr[:, corners.index("1L")], xr[:, corners.index("1R")])  # roll is excited


def test_quarter_car_sees_the_left_track():
    road = paper_figure5_road()
    t = np.linspace(0.0, 5.0, 501)
    np.testing.assert_array_equal(road.wheel_displacements(QuarterCar.paper(), t)[:, 0], road.height_at(t))
    with pytest.raises(ValueError, match="track"):
        road.height_at(t, "middle")
    with pytest.raises(ValueError, match="t must"):
        road.wheel_displacements(QuarterCar.paper(), np.array([0.0, np.nan]))


# -- ISO 8608 ---------------------------------------------------------------------------------
def test_uniform_grid_sum_agrees_with_direct_sum():
    road = ISO8608Road("C", length=100.0, speed=20.0, seed=11, right_track="coherent")
    t = np.arange(50_000) * 1e-4  # 5 s at 10 kHz: the block/angle-addition path
    s = 20.0 * t
    check = np.flatnonzero((s > 2.0) & (s < 98.0))[::7]  # away from the fades, every 7th sample
    for track, a in (("left", road._left), ("right", road._right)):
        fast = road.height_at(t, track)
        reference = _sum_direct(s[check], 2.0 * np.pi * road.frequencies, a)  # one cosine per sinusoid
        np.testing.assert_allclose(fast[check], reference, rtol=0, atol=1e-13)
    # non-uniform (shuffled) times take the direct path and give the same values
    shuffled = np.random.default_rng(0).permutation(t[:3000])
    np.testing.assert_allclose(road.height_at(shuffled), road.height_at(t[:3000])[np.argsort(np.argsort(shuffled))],
                               rtol=0, atol=1e-13)


@pytest.mark.parametrize("length, speed, delay", [(130.0, 25.0, 0.0), (130.0, 8.0, 0.37), (500.0, 20.0, 1.3)])
def test_chirp_z_sum_agrees_with_angle_addition_and_direct_sum(length, speed, delay):
    """Chirp z-transform (from 160 sinusoids) against the two other summations of the same sinusoids: the
    block angle addition on the same grid and one cosine per sinusoid and sample (every 61st sample)."""
    from plants import roads

    road = ISO8608Road("C", length=length, speed=speed, seed=5, right_track="independent")
    assert road.frequencies.size >= roads._CHIRP_MIN_SINUSOIDS
    s = speed * (np.arange(50_001) * 1e-4 - delay)  # a delayed wheel starts at negative distance
    omega = 2.0 * np.pi * road.frequencies
    assert roads._chirp_applies(s, road.frequencies)
    chirp = roads._sum_of_sinusoids(s, road.frequencies, road._right)
    tolerance = 1e-12 * road.rms
    np.testing.assert_allclose(chirp, roads._sum_uniform(s, omega, road._right), rtol=0, atol=tolerance)
    check = np.arange(0, s.size, 61)
    np.testing.assert_allclose(chirp[check], _sum_direct(s[check], omega, road._right), rtol=0, atol=tolerance)


def test_six_axle_wheels_share_one_chirp_and_match_angle_addition(monkeypatch):
    """The twelve delayed wheels of the 6-axle vehicle (two tracks) share a chirp (their grid steps differ
    by rounding only) and see what the angle-addition path gives them."""
    from plants import roads

    vehicle = MultiAxleVehicle.paper_six_axle()
    road = ISO8608Road("C", length=130.0, speed=15.0, seed=2, right_track="independent")
    t = np.arange(50_001) * 1e-4
    roads._chirp.cache_clear()
    fast = road.wheel_displacements(vehicle, t)
    assert roads._chirp.cache_info().misses == 1
    monkeypatch.setattr(roads, "_CHIRP_MIN_SINUSOIDS", 10 ** 9)  # angle addition for every column
    np.testing.assert_allclose(fast, road.wheel_displacements(vehicle, t), rtol=0, atol=1e-12 * road.rms)


def test_chirp_z_sum_only_for_uniform_frequencies_and_bounded_grids():
    from plants import roads

    s = np.arange(50_001) * 1e-3
    uniform = np.linspace(0.01, 2.8, 300)
    assert roads._chirp_applies(s, uniform)
    assert not roads._chirp_applies(s, uniform[:roads._CHIRP_MIN_SINUSOIDS - 1])  # too few sinusoids: angle addition is faster
    bent = uniform.copy()
    bent[150] += 1e-9
    assert not roads._chirp_applies(s, bent)  # a phase error of 5e-8 turns at s = 50 m if taken as uniform
    assert not roads._chirp_applies(np.arange(roads._CHIRP_MAX_SAMPLES) * 1e-3, uniform)


def test_welch_psd_matches_iso8608_over_the_band():
    """Welch PSD of the generated road, converted to a spatial PSD, against G_d(n).

    Three seeds x 3000 m at 20 m/s sampled at 120 Hz (Nyquist 3 cycles/m,
    above the 2.83 band edge), Welch (Hann, 4915 samples = 819 m segments,
    50 % overlap); band powers in six
    log-spaced bands over 0.025-2 cycles/m are compared with the exact
    integral of G_d(n) = G_d(n0) (n/n0)^-2 (DESIGN.md §5). Tolerance 10 %:
    over 20 seeds (measured when writing this test) the per-seed band ratios
    had mean 0.997-1.007 (no bias) and standard deviation 5.9 % in the lowest
    band falling to 0.9 % in the highest, so a three-seed mean has sigma
    <= 3.4 %: 10 % is about 3 sigma in the worst band. A factor-2 error
    (one- vs two-sided PSD) or a wrong exponent fails by far.
    """
    speed, fs, length = 20.0, 120.0, 3000.0
    edges = np.geomspace(0.025, 2.0, 7)
    ratios = []
    for seed in range(3):
        road = ISO8608Road("C", length=length, speed=speed, seed=seed, fade_length=0.0)
        t = np.arange(int(length / speed * fs)) / fs
        f, p_time = signal.welch(road.height_at(t), fs=fs, nperseg=4915)
        n, g_spatial = f / speed, p_time * speed  # G_d(n) = V G_t(V n)
        dn = n[1] - n[0]
        row = []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            band = (n >= a) & (n < b)
            target = _psd_integral(n[band][0] - dn / 2, n[band][-1] + dn / 2, road.gd_n0_si, 2.0)
            row.append(g_spatial[band].sum() * dn / target)
        ratios.append(row)
    mean_ratio = np.mean(ratios, axis=0)
    np.testing.assert_allclose(mean_ratio, 1.0, atol=0.10)


def test_psd_reference_values_and_variance():
    road = ISO8608Road("B", length=200.0, speed=20.0, seed=1)
    # DESIGN.md §5: class B geometric mean G_d(0.1) = 64e-6 m^3; G_d ~ n^-2
    assert road.psd(0.1) == pytest.approx(64e-6, rel=1e-15)
    assert road.psd(1.0) == pytest.approx(64e-8, rel=1e-15)
    # Variance of the sinusoids = integral of G_d over [n_min, n_max] (analytic for w = 2)
    analytic = 64e-6 * 0.1 ** 2 * (1.0 / 0.011 - 1.0 / 2.83)
    assert road.rms ** 2 == pytest.approx(analytic, rel=1e-12)
    s = np.linspace(2.0, 198.0, 200_001)
    assert np.var(road.profile(s)) == pytest.approx(analytic, rel=0.15)  # one realization over 196 m


def test_class_scaling_is_exact_for_the_same_seed():
    t = np.linspace(0.0, 5.0, 5001)
    a = ISO8608Road("A", length=100.0, speed=20.0, seed=42).height_at(t)
    b = ISO8608Road("B", length=100.0, speed=20.0, seed=42).height_at(t)
    np.testing.assert_allclose(b, 2.0 * a, rtol=1e-12, atol=1e-18)  # PSD x4 <=> heights x2
    explicit = ISO8608Road(gd_n0=64.0, length=100.0, speed=20.0, seed=42).height_at(t)
    np.testing.assert_array_equal(explicit, b)
    assert ISO8608_CLASSES == {"A": 16.0, "B": 64.0, "C": 256.0, "D": 1024.0, "E": 4096.0,
                               "F": 16384.0, "G": 65536.0, "H": 262144.0}  # DESIGN.md §5


def test_seeds_reproduce_and_differ():
    t = np.linspace(0.0, 4.0, 4001)
    first = ISO8608Road("C", length=80.0, speed=20.0, seed=7).height_at(t)
    again = ISO8608Road("C", length=80.0, speed=20.0, seed=7).height_at(t)
    other = ISO8608Road("C", length=80.0, speed=20.0, seed=8).height_at(t)
    np.testing.assert_array_equal(first, again)
    assert np.max(np.abs(first - other)) > 0.1 * np.max(np.abs(first))


def test_right_track_models():
    t = np.linspace(0.0, 10.0, 20001)
    kwargs = {"road_class": "C", "length": 200.0, "speed": 20.0, "seed": 5}
    identical = ISO8608Road(**kwargs)
    independent = ISO8608Road(**kwargs, right_track="independent")
    coherent = ISO8608Road(**kwargs, right_track="coherent")
    left = identical.height_at(t)
    np.testing.assert_array_equal(identical.height_at(t, "right"), left)
    for road in (independent, coherent):  # the left track does not depend on the right-track model
        np.testing.assert_array_equal(road.height_at(t), left)
        assert not np.allclose(road.height_at(t, "right"), left)
    # coherent, by construction: right - gamma left is an independent part of amplitude sqrt(1 - gamma^2) A
    gamma = np.exp(-coherent.frequencies * coherent.coherence_length)
    np.testing.assert_allclose(np.abs(coherent._right - gamma * coherent._left),
                               np.sqrt(1.0 - gamma ** 2) * np.abs(coherent._left), rtol=1e-12)
    # the right track's amplitudes equal the left's when identical or independent (same PSD)
    np.testing.assert_allclose(np.abs(independent._right), np.abs(independent._left), rtol=1e-12)


def test_coherent_tracks_share_long_waves_only():
    road = ISO8608Road("C", length=2000.0, speed=20.0, seed=4, right_track="coherent", fade_length=0.0)
    fs = 100.0
    t = np.arange(int(2000.0 / 20.0 * fs)) / fs
    left, right = road.height_at(t), road.height_at(t, "right")
    # model: gamma(n)^2 = exp(-2 n 2 m) is > 0.9 below 0.025 cycles/m and < 0.01 above 1.2 cycles/m.
    # Long segments resolve the low band; short ones (~77 segments, estimator bias ~1/77) the high band.
    f, coherence = signal.coherence(left, right, fs=fs, nperseg=4096)
    n = f / 20.0
    assert np.mean(coherence[(n > 0.012) & (n < 0.025)]) > 0.8
    f, coherence = signal.coherence(left, right, fs=fs, nperseg=256)
    n = f / 20.0
    assert np.mean(coherence[(n > 1.2) & (n < 2.5)]) < 0.1


def test_random_road_is_flat_before_the_start_and_fades_in():
    road = ISO8608Road("E", length=50.0, speed=10.0, seed=2, fade_length=2.0)
    s = np.linspace(-5.0, 55.0, 60001)
    h = road.profile(s)
    assert np.all(h[(s < 0.0) | (s > 50.0)] == 0.0)
    assert np.max(np.abs(np.diff(h[(s > -0.1) & (s < 0.1)]))) < 1e-4  # no step at the start
    assert np.max(np.abs(h[(s > 10.0) & (s < 40.0)])) > 0.01


# -- CSV profiles --------------------------------------------------------------------------------
def test_csv_round_trip_distance_and_time(tmp_path):
    rng = np.random.default_rng(0)
    distance = np.cumsum(rng.uniform(0.01, 0.2, 200)) - 1.0
    left, right = rng.normal(0, 0.01, 200), rng.normal(0, 0.01, 200)
    road = ProfileRoad(distance, left, speed=13.0, right=right, name="measured")
    for abscissa in ("distance", "time"):
        path = tmp_path / f"road_{abscissa}.csv"
        road.to_csv(path, abscissa=abscissa)
        back = ProfileRoad.from_csv(path, speed=13.0)
        np.testing.assert_array_equal(back.left, left)
        np.testing.assert_array_equal(back.right, right)
        np.testing.assert_allclose(back.distance, distance, rtol=1e-15, atol=1e-15)
        assert back.name == path.stem
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write leaves no temporary file


def test_csv_linear_interpolation_and_time_column(tmp_path):
    path = tmp_path / "profile.csv"
    path.write_text("# measured on a test track\nTime [s], Height (m)\n0.0, 0.0\n1.0, 0.1\n2.0, -0.1\n\n")
    road = ProfileRoad.from_csv(path, speed=5.0)
    np.testing.assert_allclose(road.distance, [0.0, 5.0, 10.0])
    np.testing.assert_allclose(road.height_at(np.array([0.5, 1.5, 3.0, -1.0])), [0.05, 0.0, -0.1, 0.0],
                               atol=1e-15)
    np.testing.assert_allclose(road.height_at(np.array([0.25]), "right"), [0.025])  # no right column: same


@pytest.mark.parametrize("text, expected", [
    ("distance,speed\n0,1\n1,2\n", r"line 1: unknown column 'speed'"),
    ("height\n0\n1\n", r"line 1: missing a 'time' \[s\] or 'distance' \[m\] column"),
    ("time\n0\n1\n", r"line 1: missing a 'height' \[m\] column"),
    ("time,distance,height\n0,0,0\n1,1,1\n", r"line 1: more than one time/distance column"),
    ("distance,height\n0,0\n1,abc\n", r"line 3, column 'height': 'abc' is not a number"),
    ("distance,height\n0,0\n1,nan\n", r"line 3, column 'height': 'nan' is not a finite number"),
    ("distance,height\n0,0\n2,0\n1,0\n", r"line 4, column 'distance': 1.0 is not greater than the previous value 2.0"),
    ("time,height\n0,0\n0,0\n", r"line 3, column 'time': 0.0 is not greater"),
    ("distance,height\n0,0\n", r"needs at least 2 data rows, found 1"),
    ("distance,height\n0,0\n1\n", r"line 3: 1 fields, but the header has 2"),
    ("", r"the file is empty"),
    ("distance,height,right,height_right\n0,0,0,0\n1,1,1,1\n", r"two right height columns"),
])
def test_malformed_csv_names_file_and_place(tmp_path, text, expected):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=expected) as info:
        ProfileRoad.from_csv(path, speed=10.0)
    assert "bad.csv" in str(info.value)


def test_missing_csv_file(tmp_path):
    with pytest.raises(ValueError, match="nowhere.csv: cannot read"):
        ProfileRoad.from_csv(tmp_path / "nowhere.csv", speed=10.0)
    with pytest.raises(ValueError, match="speed"):
        ProfileRoad.from_csv(tmp_path / "nowhere.csv", speed=0.0)


# -- paper stand-ins ------------------------------------------------------------------------------
def _passive_rms(plant, road, c=5000.0, duration=5.0, fs=2000.0):
    """RMS body acceleration of the linear passive plant on ``road`` (python-control forced response)."""
    t = np.arange(int(duration * fs) + 1) / fs
    model = plant.linear_model(c)
    inputs = np.vstack([road.wheel_displacements(plant, t).T, np.zeros((plant.n_corners, t.size))])
    response = control.forced_response(model, t, inputs)
    accel = response.outputs[model.output_labels.index(plant.body_acceleration_output)]
    return float(np.sqrt(np.mean(accel ** 2)))


def test_figure5_stand_in_gives_the_papers_passive_magnitude():
    road = paper_figure5_road()
    assert "stand" in road.name and road.speed == 10.0
    assert "cannot be matched exactly" in paper_figure5_road.__doc__
    rms = _passive_rms(QuarterCar.paper(), road)
    # Paper Table 1, passive quarter car: 5.5165 m/s^2. The stand-in's height scale was chosen to give
    # the same order (5.30 m/s^2 when written); only the magnitude is meant to agree, hence +-20 %.
    assert 0.8 * 5.5165 < rms < 1.2 * 5.5165


def test_figure9_stand_in_gives_the_papers_passive_magnitude():
    road = paper_figure9_road()
    assert "cannot be matched exactly" in paper_figure9_road.__doc__
    s = np.linspace(-5.0, 55.0, 6001)
    assert np.max(np.abs(road.profile(s, "left") - road.profile(s, "right"))) > 0.03  # left != right
    rms = _passive_rms(MultiAxleVehicle.paper_six_axle(), road)
    # Paper Table 2, passive 6-axle at the CG: 0.9212 m/s^2 (0.872 when written, with the default
    # pitch/roll inertias of plants.multi_axle); +-20 % as above.
    assert 0.8 * 0.9212 < rms < 1.2 * 0.9212


# -- shapes and value semantics ----------------------------------------------------------------
@pytest.mark.parametrize("road", [
    CosineBump(0.05, 2.0, 1.0, 10.0), Step(0.05, 1.0, 10.0, rise_length=1.0),
    ISO8608Road("B", length=50.0, speed=10.0), ProfileRoad([0.0, 10.0], [0.0, 1.0], speed=10.0),
    paper_figure9_road(),
], ids=lambda road: type(road).__name__)
def test_profiles_keep_the_input_shape(road):
    assert np.shape(road.height_at(0.2)) == ()
    assert road.height_at(np.array([])).shape == (0,)
    grid = np.linspace(-1.0, 30.0, 24).reshape(2, 3, 4)
    np.testing.assert_array_equal(road.profile(grid), road.profile(grid.ravel()).reshape(2, 3, 4))
    assert road.height_at(0.2) == pytest.approx(road.height_at(np.array([0.1, 0.2]))[1], rel=1e-12, abs=1e-16)


def test_random_roads_compare_by_parameters():
    a = ISO8608Road("B", length=100.0, speed=20.0, seed=1)
    assert a == ISO8608Road("B", length=100.0, speed=20.0, seed=1)
    assert hash(a) == hash(ISO8608Road("B", length=100.0, speed=20.0, seed=1))
    assert a != ISO8608Road("B", length=100.0, speed=20.0, seed=2)
    assert paper_figure5_road() == paper_figure5_road()
