"""The Monte-Carlo model error (riderless.analysis.uncertainty): what a draw perturbs, and the
interval the fraction is reported with."""

from __future__ import annotations

import numpy as np
import pytest

from riderless.analysis import uncertainty
from riderless.analysis.design import Coefficients, spectral_radius


def test_a_draw_scales_exactly_the_twelve_nonzero_coefficients():
    c = Coefficients.paper()
    assert c.nonzero.size == 12  # S0: 4, S2: 2 (its first column is zero), D1: 4, B: 2
    factors = np.arange(1, 13) / 10
    p = uncertainty.perturbed(c, factors)
    ratio = np.divide(p.vector(), c.vector(), out=np.zeros(14), where=c.vector() != 0)
    assert ratio[c.nonzero] == pytest.approx(factors, rel=1e-15)
    assert np.all(p.vector()[c.vector() == 0] == 0)
    assert np.array_equal(p.roll_input, c.roll_input)  # E is not part of the set


def test_zero_bound_draws_are_the_nominal_loop(analysis_design):
    d = analysis_design
    speeds, gains = d.speeds[::8], d.gains[::8]
    (task,) = uncertainty.tasks(d, 0.0, 3, 1, speeds, gains)
    result = uncertainty.run_draws(task)
    nominal = spectral_radius(d.closed_loop()[::8])
    assert np.all(result.factors == 1.0)
    assert result.worst_radius == pytest.approx(np.full(3, nominal.max()), rel=1e-15)
    assert not result.unstable.any()


def test_draws_are_cut_into_tasks_of_fixed_size_with_their_own_seeds(analysis_design):
    d = analysis_design
    tasks = uncertainty.tasks(d, 0.2, 2 * uncertainty.DRAWS_PER_TASK + 3, 9, d.speeds[:2], d.gains[:2])
    assert [t.count for t in tasks] == [uncertainty.DRAWS_PER_TASK, uncertainty.DRAWS_PER_TASK, 3]
    assert len({t.seed.spawn_key for t in tasks}) == 3


def test_the_wilson_interval_of_the_unstable_fraction():
    # 0 of 1000: [0, z^2 / (N + z^2)]; 10 of 1000: the textbook value 0.54 %-1.83 %
    assert uncertainty.wilson_interval(0, 1000) == pytest.approx((0.0, 1.96**2 / (1000 + 1.96**2)), abs=1e-12)
    low, high = uncertainty.wilson_interval(10, 1000)
    assert (round(low, 4), round(high, 4)) == (0.0054, 0.0183)
