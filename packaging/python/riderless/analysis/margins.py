"""Stability margins of the sampled loop at the plant input, loop broken at T_delta.

With the loop broken where T_delta enters the plant, the signal that comes back is
K (zI - Ad)^-1 Bd times the one sent; in the negative-feedback convention the loop gain is

    L(z) = -K (zI - Ad)^-1 Bd,   z = exp(j w h),  0 <= w <= pi/h (Nyquist),

a scalar. The margins are those of L (the loop must be stable first: spectral radius of
Ad + Bd K below 1):

- gain margins, lower and upper (dB): the factors k < 1 and k > 1 nearest to 1 at which
  k L passes through -1, i.e. k = -1/L where L is real and negative (phase crossings,
  including w = 0 and w = pi/h). The bicycle is open-loop unstable, so the lower margin is
  finite: reducing the gain loses stability too.
- phase margin (deg): at each gain crossing |L| = 1, pi - |arg L|; the smallest.
- delay margin (s): the extra input delay tau that brings L exp(-j w tau) onto -1 at a gain
  crossing w: tau = ((arg L + pi) mod 2 pi) / w; the smallest.
- disk margin: the symmetric (balanced, sigma = 0) disk margin of Seiler, Packard and Gahinet
  (2020): alpha = 1 / max_w |S - T| / 2 = 2 / max_w |(1 - L)/(1 + L)|, with S = 1/(1 + L) and
  T = L/(1 + L). The loop stays stable for every simultaneous gain and phase change
  f = (1 + d/2)/(1 - d/2), |d| < alpha: gains in [(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)]
  and phases up to +-2 atan(alpha/2).

L is evaluated from the eigen-decomposition of Ad (a sum of first-order terms), on a
log-spaced grid in w refined by root finding (crossings) and bounded minimization (the peak).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from riderless.analysis.design import zoh

GRID_POINTS = 4000


@dataclass(frozen=True)
class Margins:
    """The margins of one loop (inf where there is no crossing)."""

    stable: bool
    spectral_radius: float
    gain_margin_lower_db: float
    gain_margin_upper_db: float
    phase_margin_deg: float
    delay_margin_s: float
    disk_margin: float
    disk_margin_w: float  # rad/s where |S - T| peaks

    def to_json(self) -> dict:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


class LoopGain:
    """L(theta) = -K (e^{j theta} I - Ad)^-1 Bd, theta = w h, as a sum over Ad's eigenvalues."""

    def __init__(self, ad: np.ndarray, bd: np.ndarray, k: np.ndarray):
        ad = np.atleast_2d(ad)
        lam, vec = np.linalg.eig(ad)
        self.poles = lam
        self.residues = -(np.atleast_1d(k) @ vec) * np.linalg.solve(vec, np.atleast_1d(bd))

        self._terms = list(zip(self.residues.tolist(), self.poles.tolist(), strict=True))

    def __call__(self, theta):
        """L on an array of theta."""
        z = np.exp(1j * np.asarray(theta, dtype=float))
        return np.sum(self.residues / (z[..., None] - self.poles), axis=-1)

    def at(self, theta: float) -> complex:
        """L at one theta (plain complex arithmetic: the root finders call this many times)."""
        z = cmath.exp(1j * theta)
        return sum(r / (z - p) for r, p in self._terms)


def _roots(f, values: np.ndarray, grid: np.ndarray) -> list[float]:
    """Roots of a real function f of theta with these values on the grid: sign changes, refined by brentq."""
    roots = [float(grid[i]) for i in np.flatnonzero(values == 0.0)]
    for i in np.flatnonzero(values[:-1] * values[1:] < 0.0):
        roots.append(brentq(f, grid[i], grid[i + 1], xtol=1e-14))
    return roots


def theta_grid(points: int = GRID_POINTS) -> np.ndarray:
    return np.concatenate([[0.0], np.geomspace(1e-6, math.pi, points)])


def margins(ad: np.ndarray, bd: np.ndarray, k: np.ndarray, h: float, points: int = GRID_POINTS) -> Margins:
    """The margins of the loop x+ = Ad x + Bd u, u = K x, broken at u (sample period h)."""
    closed = np.atleast_2d(ad) + np.outer(np.atleast_1d(bd), np.atleast_1d(k))
    radius = float(np.max(np.abs(np.linalg.eigvals(closed))))
    loop = LoopGain(ad, bd, k)
    grid = theta_grid(points)
    on_grid = loop(grid)

    # Phase crossings (L real): Im L = 0 inside (0, pi), and L is real at 0 and pi.
    crossings = [0.0, math.pi, *_roots(lambda t: loop.at(t).imag, on_grid.imag[1:-1], grid[1:-1])]
    factors = [-1.0 / loop.at(t).real for t in crossings if loop.at(t).real < 0.0]
    below = [f for f in factors if f < 1.0]
    above = [f for f in factors if f > 1.0]
    lower = 20.0 * math.log10(max(below)) if below else -math.inf
    upper = 20.0 * math.log10(min(above)) if above else math.inf

    # Gain crossings |L| = 1: phase and delay margins.
    phase, delay = math.inf, math.inf
    for t in _roots(lambda t: abs(loop.at(t)) - 1.0, np.abs(on_grid) - 1.0, grid):
        angle = cmath.phase(loop.at(t))
        phase = min(phase, math.degrees(math.pi - abs(angle)))
        if t > 0.0:
            delay = min(delay, ((angle + math.pi) % (2.0 * math.pi)) / (t / h))

    # Disk margin: the peak of |S - T| = |(1 - L)/(1 + L)|, from the grid, then refined.
    def s_minus_t(t: float) -> float:
        ell = loop.at(t)
        return abs((1.0 - ell) / (1.0 + ell))

    values = np.abs((1.0 - on_grid) / (1.0 + on_grid))
    i = int(np.argmax(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best_t, best = float(grid[i]), float(values[i])
    if hi > lo:
        refined = minimize_scalar(lambda t: -s_minus_t(t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        if -refined.fun > best:
            best_t, best = float(refined.x), float(-refined.fun)
    return Margins(
        stable=radius < 1.0,
        spectral_radius=radius,
        gain_margin_lower_db=lower,
        gain_margin_upper_db=upper,
        phase_margin_deg=phase,
        delay_margin_s=delay,
        disk_margin=2.0 / best,
        disk_margin_w=best_t / h,
    )


def disk_margin_gains_db(alpha: float) -> tuple[float, float]:
    """The gain range the symmetric disk margin alpha guarantees, in dB."""
    if alpha >= 2.0:
        return -math.inf, math.inf
    return 20.0 * math.log10((2.0 - alpha) / (2.0 + alpha)), 20.0 * math.log10((2.0 + alpha) / (2.0 - alpha))


def disk_margin_phase_deg(alpha: float) -> float:
    return math.degrees(2.0 * math.atan(alpha / 2.0))


def margins_vs_speed(design) -> list[Margins]:
    """The margins at each speed of the design's fine grid, with the FMU's gains."""
    ad, bd = zoh(design.coefficients.a(design.speeds), design.coefficients.b(), design.h)
    return [margins(ad[i], bd[i], design.gains[i], design.h) for i in range(len(design.speeds))]


def margins_chunk(chunk: tuple) -> list[Margins]:
    """The margins of a chunk of speeds: (Ad (n, 4, 4), Bd (n, 4), K (n, 4), h) (runs on a worker)."""
    ad, bd, gains, h = chunk
    return [margins(ad[i], bd[i], gains[i], h) for i in range(len(gains))]


def chunks(design, size: int = 100) -> list[tuple]:
    ad, bd = zoh(design.coefficients.a(design.speeds), design.coefficients.b(), design.h)
    return [
        (ad[i : i + size], bd[i : i + size], design.gains[i : i + size], design.h) for i in range(0, len(design.speeds), size)
    ]


def section(design, results: list[Margins]) -> dict:
    """The JSON section: every margin vs speed, and where each is worst."""
    v = design.speeds
    fields = ("spectral_radius", "gain_margin_lower_db", "gain_margin_upper_db", "phase_margin_deg", "delay_margin_s", "disk_margin")
    table = {f: np.array([getattr(r, f) for r in results]) for f in fields}

    def worst(field: str, largest: bool = False):
        i = int(np.argmax(table[field]) if largest else np.argmin(table[field]))
        return float(table[field][i]), float(v[i])

    summary = {"all_stable": bool(all(r.stable for r in results))}
    for field, largest in (
        ("disk_margin", False),
        ("phase_margin_deg", False),
        ("delay_margin_s", False),
        ("gain_margin_upper_db", False),
        ("gain_margin_lower_db", True),
        ("spectral_radius", True),
    ):
        value, where = worst(field, largest)
        key = f"{field}_{'max' if largest else 'min'}"
        summary[key], summary[key + "_v"] = value, where
    alpha = summary["disk_margin_min"]
    summary["disk_margin_min_gains_db"] = list(disk_margin_gains_db(alpha))
    summary["disk_margin_min_phase_deg"] = disk_margin_phase_deg(alpha)
    summary["at_v_min"] = {"v": float(v[0]), **results[0].to_json()}
    return {
        "definition": "loop broken at T_delta, L = -K (zI - Ad)^-1 Bd; disk margin balanced (sigma = 0): alpha = 2 / max |S - T|",
        "h": design.h,
        "v": v.tolist(),
        **{f: table[f].tolist() for f in fields},
        "summary": summary,
    }
