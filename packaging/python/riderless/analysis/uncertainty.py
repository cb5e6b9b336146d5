"""Monte-Carlo draws of model error: is the frozen-speed sampled loop still stable?

Each draw scales every nonzero coefficient of A(v) rows 3-4 and of B (12 for the paper's
bicycle: S0 4, S2 2, D1 4, B 2) by its own factor, uniform in [1 - r, 1 + r]; the controller
is the built one (the FMU's gains, its period). A draw is unstable if the sampled loop
Ad(v) + Bd(v) K(v) has spectral radius >= 1 at any speed of the grid.

The draws are cut into tasks of a fixed size, each with its own seed spawned from one
numpy SeedSequence, so the draws and the verdicts are the same whatever runs the tasks
and in whatever order (riderless.analysis.campaign).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from riderless.analysis.design import Coefficients, closed_loop_matrices, spectral_radius

DRAWS_PER_TASK = 25


@dataclass(frozen=True)
class DrawTask:
    """One task: `count` draws at relative bound `bound`, seeded by `seed` (a spawned SeedSequence)."""

    index: int
    bound: float
    count: int
    seed: np.random.SeedSequence
    coefficients: Coefficients
    speeds: np.ndarray
    gains: np.ndarray
    h: float


@dataclass(frozen=True)
class DrawResults:
    """Per draw: the factors, the worst spectral radius over the speeds and where it is."""

    factors: np.ndarray  # (count, number of nonzero coefficients)
    worst_radius: np.ndarray  # (count,)
    worst_speed: np.ndarray  # (count,) m/s

    @property
    def unstable(self) -> np.ndarray:
        return self.worst_radius >= 1.0


def draw_factors(rng: np.random.Generator, count: int, size: int, bound: float) -> np.ndarray:
    return rng.uniform(1.0 - bound, 1.0 + bound, size=(count, size))


def perturbed(coefficients: Coefficients, factors: np.ndarray) -> Coefficients:
    values = coefficients.vector().copy()
    values[coefficients.nonzero] *= factors
    return coefficients.with_vector(values)


def run_draws(task: DrawTask) -> DrawResults:
    """The draws of one task (a pure function of the task: what the workers run)."""
    rng = np.random.default_rng(task.seed)
    factors = draw_factors(rng, task.count, task.coefficients.nonzero.size, task.bound)
    worst, where = np.empty(task.count), np.empty(task.count)
    for i, f in enumerate(factors):
        radii = spectral_radius(closed_loop_matrices(perturbed(task.coefficients, f), task.speeds, task.gains, task.h))
        j = int(np.argmax(radii))
        worst[i], where[i] = radii[j], task.speeds[j]
    return DrawResults(factors, worst, where)


def tasks(design, bound: float, draws: int, seed: int, speeds: np.ndarray, gains: np.ndarray) -> list[DrawTask]:
    """The tasks of `draws` draws at `bound`; the seed tree depends only on (seed, bound, draws)."""
    counts = [DRAWS_PER_TASK] * (draws // DRAWS_PER_TASK) + ([draws % DRAWS_PER_TASK] if draws % DRAWS_PER_TASK else [])
    root = np.random.SeedSequence([seed, round(bound * 1e6)])
    return [
        DrawTask(i, bound, n, s, design.coefficients, speeds, gains, design.h)
        for i, (n, s) in enumerate(zip(counts, root.spawn(len(counts)), strict=True))
    ]


def merge(results: list[DrawResults]) -> DrawResults:
    return DrawResults(
        np.concatenate([r.factors for r in results]),
        np.concatenate([r.worst_radius for r in results]),
        np.concatenate([r.worst_speed for r in results]),
    )


def wilson_interval(unstable: int, draws: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of the unstable fraction (sound also at 0 of N)."""
    if draws == 0:
        return 0.0, 1.0
    p = unstable / draws
    centre = (p + z * z / (2 * draws)) / (1 + z * z / draws)
    half = z / (1 + z * z / draws) * math.sqrt(p * (1 - p) / draws + z * z / (4 * draws * draws))
    return max(0.0, centre - half), min(1.0, centre + half)
