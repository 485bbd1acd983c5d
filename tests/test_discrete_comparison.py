"""experiments.discrete_comparison: the discrete design against Tustin of the continuous K, in the loop.

Reference property: the discrete design (dhinfsyn) solves the H-infinity problem of the
sampled generalized plant (`synthesis.discrete.sample_generalized_plant`, the energy sampling
by default), so no discrete controller -- Tustin of the continuous K included -- has a
sampled-loop norm below its gamma_opt (the optimum is a lower bound).
"""

import math

import pytest

from experiments.discrete_comparison import compare_discrete, format_comparison


@pytest.mark.slow  # ~13 s: two syntheses and two loop simulations; `semiactive bench synth --discrete` runs it too
def test_quarter_car_at_200_hz():
    rows = compare_discrete("quarter_car", (200.0,), duration=0.5, engine="numpy")
    assert [r.method for r in rows] == ["tustin", "dhinfsyn"]
    tustin, discrete = rows
    assert tustin.discrete_norm >= discrete.discrete_gamma_opt * (1 - 1e-6)
    assert discrete.discrete_norm <= tustin.discrete_norm
    for row in rows:
        assert row.rate_hz == 200.0 and math.isfinite(row.metrics["rms_accel"])
    assert "d/t - 1" in format_comparison(rows)
    assert all(math.isfinite(r.comfort_h2) and r.comfort_h2 > 0 for r in rows)


def test_bad_rates_are_named():
    with pytest.raises(ValueError, match="rates_hz"):
        compare_discrete("quarter_car", (0.0,))
    with pytest.raises(ValueError, match="rates_hz"):
        compare_discrete("quarter_car", (3000.0,), dt=1e-4)
    with pytest.raises(ValueError, match="sampling"):
        compare_discrete("quarter_car", (200.0,), sampling="tustin")
