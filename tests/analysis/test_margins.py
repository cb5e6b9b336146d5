"""analyze's margins (riderless.analysis.margins) on loops whose margins are known.

1. A first-order sampled loop x+ = a x + b u, u = -k x, whose margins are analytic.
2. The built design's loop at several speeds: each margin is checked by what it means,
   with eigenvalues instead of frequency responses: the loop with the gain scaled by the
   gain margin, rotated by the phase margin, or perturbed anywhere on the disk-margin disk
   has a closed-loop eigenvalue on the unit circle, and is stable just inside.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from riderless.analysis.design import Coefficients, zoh
from riderless.analysis.margins import disk_margin_gains_db, margins
from riderless.gain_schedule import GainSchedule


def first_order(a: float, b: float, k: float, h: float = 0.01):
    return margins(np.array([[a]]), np.array([b]), np.array([-k]), h)


def test_unstable_first_order_loop_has_its_analytic_margins():
    # a = 1.2, b k = 1: closed-loop pole 0.2; stable for gain factors c in (0.2, 2.2);
    # |L| = 1 at cos(theta) = a / 2, where arg L = -126.87 deg; S - T = (z - 2.2)/(z - 0.2)
    # peaks at z = -1: 3.2 / 1.2.
    m = first_order(1.2, 1.0, 1.0, h=0.01)
    assert m.stable and m.spectral_radius == pytest.approx(0.2, abs=1e-14)
    assert m.gain_margin_lower_db == pytest.approx(20 * math.log10(0.2), abs=1e-9)
    assert m.gain_margin_upper_db == pytest.approx(20 * math.log10(2.2), abs=1e-9)
    assert m.phase_margin_deg == pytest.approx(180.0 - math.degrees(math.acos(-0.6)), abs=1e-7)
    # one sample of delay puts a pole on the unit circle: z^2 - 1.2 z + 1 = 0
    assert m.delay_margin_s == pytest.approx(0.01, rel=1e-9)
    assert m.disk_margin == pytest.approx(2.0 / (3.2 / 1.2), rel=1e-9)
    assert m.disk_margin_w == pytest.approx(math.pi / 0.01, rel=1e-9)


def test_stable_first_order_loop_has_no_lower_gain_margin():
    # a = 0.5, b k = 0.3: stable for c in (-5/3, 5); no positive lower limit.
    m = first_order(0.5, 1.0, 0.3)
    assert m.gain_margin_lower_db == -math.inf
    assert m.gain_margin_upper_db == pytest.approx(20 * math.log10(5.0), abs=1e-9)
    # |L| = 0.3 / |z - 0.5| <= 0.6 < 1: no gain crossing, no phase or delay limit
    assert m.phase_margin_deg == math.inf and m.delay_margin_s == math.inf
    # S - T = (z - 0.8)/(z - 0.2): largest at z = -1, 1.8 / 1.2
    assert m.disk_margin == pytest.approx(2.0 / 1.5, rel=1e-9)


def test_the_disk_margin_gain_range_is_the_balanced_disk():
    assert disk_margin_gains_db(0.75) == pytest.approx(
        (20 * math.log10(1.25 / 2.75), 20 * math.log10(2.75 / 1.25)), abs=1e-12
    )


def _radius(ad, bd, k, factor: complex) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(ad + factor * np.outer(bd, k)))))


@pytest.mark.parametrize("v", [1.0, 1.05, 2.0, 3.3, 5.0])
def test_design_margins_mean_what_they_say(schedule_json, controller_fmu, v):
    schedule = GainSchedule.load(schedule_json)
    h = float(next(x.start for x in controller_fmu.model_description.modelVariables if x.name == "sample_period"))
    c = Coefficients.from_json(schedule_json)
    ad, bd = zoh(c.a([v]), c.b(), h)
    ad, bd, k = ad[0], bd[0], schedule.gains(v)
    m = margins(ad, bd, k, h)
    assert m.stable
    # gain margins: a closed-loop eigenvalue on the unit circle at each limit, stable inside
    for db in (m.gain_margin_lower_db, m.gain_margin_upper_db):
        c_limit = 10 ** (db / 20)
        assert _radius(ad, bd, k, c_limit) == pytest.approx(1.0, abs=1e-8)
    assert _radius(ad, bd, k, 10 ** (m.gain_margin_lower_db / 20) * 1.001) < 1.0
    assert _radius(ad, bd, k, 10 ** (m.gain_margin_upper_db / 20) / 1.001) < 1.0
    # phase margin: the loop rotated by the margin (one direction or the other) is marginal
    turned = [_radius(ad, bd, k, cmath.exp(s * 1j * math.radians(m.phase_margin_deg))) for s in (1, -1)]
    assert min(abs(r - 1.0) for r in turned) < 1e-8
    # disk margin: every f = (1 + d/2)/(1 - d/2) with |d| < alpha keeps the loop stable, and
    # one d on the circle |d| = alpha puts an eigenvalue on the unit circle
    angles = np.linspace(0.0, 2 * math.pi, 721)
    inside = [_radius(ad, bd, k, (1 + d / 2) / (1 - d / 2)) for d in 0.999 * m.disk_margin * np.exp(1j * angles)]
    edge = [_radius(ad, bd, k, (1 + d / 2) / (1 - d / 2)) for d in 1.001 * m.disk_margin * np.exp(1j * angles)]
    assert max(inside) < 1.0 < max(edge)
