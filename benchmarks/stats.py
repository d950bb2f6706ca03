"""Leaderboard statistics: per-cell costs, paired tests, worst episodes, the paper's costs.

Pure functions of the episode records (and of the run's ``config.json``, for the step
length of records written before ``elapsed_m``). A cell is one (world, planner, team
size); a failed episode counts at the cost elapsed when it ended (:func:`elapsed_cost_m`)
in the statistics over every episode, and not at all in those over successes. Read by
the report (:mod:`benchmarks.report`), the plots (:mod:`benchmarks.plots`), the sweeps
and the RL card (:mod:`benchmarks.rl_card`).

(Named ``stats``, not ``statistics``: a script run from this folder would put it in front
of the standard library's module of that name.)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats as scipy_stats

#: Paper's mean cost per episode [grid cells] (DESIGN.md section 8), by world, then
#: planner name in ``agents.registry``, then team size.
PAPER_COST_CELLS: dict[str, dict[str, dict[int, float]]] = {
    "maze": {
        "optimistic": {1: 207.50, 2: 144.88, 3: 144.44},
        "lsa_lsp": {1: 162.46, 2: 133.12, 3: 132.66},
        "mrlsp": {1: 162.46, 2: 134.22, 3: 132.30},
        "known_map": {1: 130.55, 2: 130.55, 3: 130.55},
    },
    "office": {
        "optimistic": {1: 206.90, 2: 167.56, 3: 156.25},
        "lsa_lsp": {1: 159.84, 2: 161.96, 3: 158.23},
        "mrlsp": {1: 159.84, 2: 145.28, 3: 149.10},
        "known_map": {1: 129.48, 2: 129.48, 3: 129.48},
    },
}
#: Other names the learned planners may be registered under.
PAPER_ALIASES: dict[str, str] = {"mr_lsp": "mrlsp", "lsalsp": "lsa_lsp", "lsa-lsp": "lsa_lsp"}
KNOWN_MAP = "known_map"
CONFIDENCE = 0.95
#: Rows of each world and team size in the worst-episodes table.
WORST_EPISODES = 5


def step_length_m(world: str, config: Mapping[str, Any] | None = None) -> float:
    """Length of one move [m] in ``world`` under the run settings ``config``.

    Args:
        world: World kind (``office`` or ``maze``).
        config: The run's ``config.json`` (``small_worlds`` and per-world ``env``
            keyword arguments); ``None`` means full-size worlds with default settings.

    Returns:
        ``step_cells`` (the env setting, else its default) x the world's resolution.
    """
    from mrlsp_env.envs.config import NavConfig
    from mrlsp_env.worlds import spec

    config = config or {}
    env = (config.get("env") or {}).get(world, {})
    step_cells = float(env.get("step_cells", NavConfig().step_cells))
    world_config = spec(world).config(small=bool(config.get("small_worlds")))
    return step_cells * float(world_config.resolution_m)


def elapsed_cost_m(record: Mapping[str, Any], step_m: float) -> float:
    """Cost of an episode counting failures [m]: ``cost_m`` on success, else elapsed.

    Uses the record's ``elapsed_m`` when it has one, else ``steps x step_m``.
    """
    if _succeeded(record):
        return float(record["cost_m"])
    if record.get("elapsed_m") is not None:
        return float(record["elapsed_m"])
    return float(record.get("steps") or 0) * step_m


def _succeeded(record: Mapping[str, Any]) -> bool:
    return bool(record["success"]) and record["cost_m"] is not None and record["error"] is None


@dataclass(frozen=True)
class CellStats:
    """Statistics of one (world, planner, team size) cell.

    Attributes:
        episodes: Episodes recorded.
        successes: Episodes that reached the goal.
        errors: Episodes whose planner or env raised.
        mean_cost_m: Mean cost of the successful episodes [m] (``nan`` if none).
        se_cost_m: Standard error of that mean [m] (``nan`` below 2 successes).
        ci_low_m: Lower end of its 95% t confidence interval [m].
        ci_high_m: Upper end [m].
        ratio_to_known: Mean cost over the known-map planner's mean cost on the seeds
            where both succeeded (``nan`` without known-map results).
        mean_all_m: Mean cost counting failures at their elapsed cost [m], over every
            episode (:func:`elapsed_cost_m`).
        se_all_m: Its standard error [m].
        ci_all_low_m: Lower end of its 95% t confidence interval [m].
        ci_all_high_m: Upper end [m].
        median_all_m: Median cost counting failures [m], over every episode.
        median_cost_m: Median cost of the successful episodes [m].
        ratio_all_to_known: Total cost counting failures over the known-map planner's
            total on the seeds both played (``nan`` without known-map results).
    """

    episodes: int
    successes: int
    errors: int
    mean_cost_m: float
    se_cost_m: float
    ci_low_m: float
    ci_high_m: float
    ratio_to_known: float
    mean_all_m: float = math.nan
    se_all_m: float = math.nan
    ci_all_low_m: float = math.nan
    ci_all_high_m: float = math.nan
    median_all_m: float = math.nan
    median_cost_m: float = math.nan
    ratio_all_to_known: float = math.nan

    @property
    def success_rate(self) -> float:
        """Successes over episodes."""
        return self.successes / self.episodes if self.episodes else math.nan


@dataclass(frozen=True)
class PairedDiff:
    """Paired difference of cost, planner ``a`` minus planner ``b``, on shared seeds.

    Attributes:
        world: World kind.
        robots: Team size.
        a: First planner.
        b: Second planner.
        seeds: Seeds where both succeeded.
        mean_diff_m: Mean of ``cost_a - cost_b`` [m].
        ci_low_m: Lower end of the 95% t confidence interval [m].
        ci_high_m: Upper end [m].
        p_value: Two-sided paired t-test p value (``nan`` when undefined).
    """

    world: str
    robots: int
    a: str
    b: str
    seeds: int
    mean_diff_m: float
    ci_low_m: float
    ci_high_m: float
    p_value: float


def _mean_ci(values: Sequence[float]) -> tuple[float, float, float, float]:
    """Mean, standard error and 95% t interval of ``values`` (``nan`` where undefined)."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan, math.nan
    mean = math.fsum(values) / n
    if n < 2:
        return mean, math.nan, math.nan, math.nan
    var = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
    se = math.sqrt(var / n)
    half = float(scipy_stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) * se
    return mean, se, mean - half, mean + half


def success_costs(
    records: Iterable[Mapping[str, Any]],
) -> dict[tuple[str, str, int], dict[int, float]]:
    """``(world, planner, robots) -> {seed: cost_m}`` of the successful episodes."""
    out: dict[tuple[str, str, int], dict[int, float]] = {}
    for r in records:
        key = (r["world"], r["planner"], int(r["robots"]))
        costs = out.setdefault(key, {})
        if _succeeded(r):
            costs[int(r["seed"])] = float(r["cost_m"])
    return out


def cell_stats(
    records: Sequence[Mapping[str, Any]], config: Mapping[str, Any] | None = None
) -> dict[tuple[str, str, int], CellStats]:
    """Statistics of every (world, planner, robots) cell present in ``records``.

    Args:
        records: Episode records.
        config: The run's ``config.json``, for the step length of records without
            ``elapsed_m`` (see :func:`step_length_m`).
    """
    costs = success_costs(records)
    elapsed = _elapsed_costs(records, config)
    counts: dict[tuple[str, str, int], list[int]] = {}
    for r in records:
        key = (r["world"], r["planner"], int(r["robots"]))
        c = counts.setdefault(key, [0, 0, 0])
        c[0] += 1
        c[1] += int(bool(r["success"]) and r["error"] is None)
        c[2] += int(r["error"] is not None)
    out = {}
    for key in sorted(counts):
        world, _, robots = key
        by_seed = costs[key]
        values = [by_seed[s] for s in sorted(by_seed)]
        mean, se, lo, hi = _mean_ci(values)
        known = costs.get((world, KNOWN_MAP, robots), {})
        shared = sorted(set(by_seed) & set(known))
        ratio = (
            math.fsum(by_seed[s] for s in shared) / math.fsum(known[s] for s in shared)
            if shared and math.fsum(known[s] for s in shared) > 0
            else math.nan
        )
        episodes, successes, errors = counts[key]
        every = elapsed[key]
        all_values = [every[s] for s in sorted(every)]
        all_mean, all_se, all_lo, all_hi = _mean_ci(all_values)
        known_all = elapsed.get((world, KNOWN_MAP, robots), {})
        both = sorted(set(every) & set(known_all))
        known_total = math.fsum(known_all[s] for s in both)
        ratio_all = (
            math.fsum(every[s] for s in both) / known_total
            if both and known_total > 0
            else math.nan
        )
        out[key] = CellStats(
            episodes,
            successes,
            errors,
            mean,
            se,
            lo,
            hi,
            ratio,
            all_mean,
            all_se,
            all_lo,
            all_hi,
            _median(all_values),
            _median(values),
            ratio_all,
        )
    return out


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else math.nan


def _elapsed_costs(
    records: Iterable[Mapping[str, Any]], config: Mapping[str, Any] | None = None
) -> dict[tuple[str, str, int], dict[int, float]]:
    """``(world, planner, robots) -> {seed: cost counting failures}`` of every episode."""
    out: dict[tuple[str, str, int], dict[int, float]] = {}
    steps_m: dict[str, float] = {}
    for r in records:
        if not _succeeded(r) and r.get("elapsed_m") is None and r["world"] not in steps_m:
            steps_m[r["world"]] = step_length_m(r["world"], config)
        key = (r["world"], r["planner"], int(r["robots"]))
        out.setdefault(key, {})[int(r["seed"])] = elapsed_cost_m(
            r, steps_m.get(r["world"], math.nan)
        )
    return out


def paired_diffs(
    records: Sequence[Mapping[str, Any]],
    every_episode: bool = False,
    config: Mapping[str, Any] | None = None,
) -> list[PairedDiff]:
    """Paired cost differences of every pair of planners, per world and team size.

    Args:
        records: Episode records.
        every_episode: Compare every seed both planners played, a failed episode
            charged its elapsed cost (:func:`elapsed_cost_m`); by default only the
            seeds where both succeeded.
        config: The run's ``config.json``, for the step length of old records.
    """
    costs = _elapsed_costs(records, config) if every_episode else success_costs(records)
    out = []
    groups = sorted({(w, r) for w, _, r in costs})
    for world, robots in groups:
        names = sorted(p for w, p, r in costs if (w, r) == (world, robots))
        for a, b in itertools.combinations(names, 2):
            ca, cb = costs[(world, a, robots)], costs[(world, b, robots)]
            seeds = sorted(set(ca) & set(cb))
            diffs = [ca[s] - cb[s] for s in seeds]
            mean, se, lo, hi = _mean_ci(diffs)
            # Differences equal up to rounding have no spread to test (a t test of them
            # would only measure floating-point noise).
            spread = len(diffs) >= 2 and se > 1e-9 * max(1.0, *map(abs, diffs))
            if spread:
                p_value = float(
                    scipy_stats.ttest_rel([ca[s] for s in seeds], [cb[s] for s in seeds])[1]
                )
            elif len(diffs) >= 2:  # identical differences: the interval is a point
                lo = hi = mean
                p_value = math.nan
            else:
                p_value = math.nan
            out.append(PairedDiff(world, robots, a, b, len(seeds), mean, lo, hi, p_value))
    return out


def paper_cost(world: str, planner: str, robots: int) -> float:
    """The paper's mean cost [grid cells] for this cell, or ``nan`` if it has none."""
    name = PAPER_ALIASES.get(planner, planner)
    return PAPER_COST_CELLS.get(world, {}).get(name, {}).get(robots, math.nan)


def paper_ratio(world: str, planner: str, robots: int) -> float:
    """The paper's cost over its known-map cost, or ``nan``."""
    known = paper_cost(world, KNOWN_MAP, robots)
    return paper_cost(world, planner, robots) / known


@dataclass(frozen=True)
class WorstEpisode:
    """An episode among the most expensive relative to the known-map cost of its seed.

    Attributes:
        world: World kind.
        robots: Team size.
        planner: Planner name.
        seed: World seed.
        cost_m: Cost counting failures [m] (:func:`elapsed_cost_m`).
        known_m: The known-map planner's cost on the same seed [m].
        success: Whether the episode reached the goal.
    """

    world: str
    robots: int
    planner: str
    seed: int
    cost_m: float
    known_m: float
    success: bool

    @property
    def ratio(self) -> float:
        """Cost over the known-map cost."""
        return self.cost_m / self.known_m if self.known_m > 0 else math.inf


def worst_episodes(
    records: Sequence[Mapping[str, Any]],
    config: Mapping[str, Any] | None = None,
    count: int = WORST_EPISODES,
) -> list[WorstEpisode]:
    """Per world and team size, the ``count`` episodes with the highest cost ratio.

    The ratio divides an episode's cost counting failures by the known-map planner's
    cost on the same seed; episodes of seeds without a known-map record are left out.
    Ties go to the planner name, then the seed.
    """
    elapsed = _elapsed_costs(records, config)
    succeeded = {
        (r["world"], r["planner"], int(r["robots"]), int(r["seed"])): _succeeded(r) for r in records
    }
    found: dict[tuple[str, int], list[WorstEpisode]] = {}
    for (world, planner, robots), by_seed in sorted(elapsed.items()):
        if planner == KNOWN_MAP:
            continue
        known = elapsed.get((world, KNOWN_MAP, robots), {})
        for seed, cost in by_seed.items():
            if seed in known:
                success = succeeded[(world, planner, robots, seed)]
                found.setdefault((world, robots), []).append(
                    WorstEpisode(world, robots, planner, seed, cost, known[seed], success)
                )
    out = []
    for key in sorted(found):
        ranked = sorted(found[key], key=lambda e: (-e.ratio, e.planner, e.seed))
        out += ranked[:count]
    return out


@dataclass(frozen=True)
class Tables:
    """Everything a leaderboard page shows, computed once from the records.

    Attributes:
        cells: :func:`cell_stats`.
        diffs: :func:`paired_diffs` on the seeds where both planners succeeded.
        diffs_all: :func:`paired_diffs` over every episode.
        worst: :func:`worst_episodes`.
    """

    cells: dict[tuple[str, str, int], CellStats]
    diffs: list[PairedDiff]
    diffs_all: list[PairedDiff]
    worst: list[WorstEpisode]


def tables(records: Sequence[Mapping[str, Any]], config: Mapping[str, Any] | None) -> Tables:
    """The :class:`Tables` of ``records`` under the run settings ``config``."""
    return Tables(
        cell_stats(records, config),
        paired_diffs(records),
        paired_diffs(records, every_episode=True, config=config),
        worst_episodes(records, config),
    )
