"""Team steps per second of ``office_v0`` and ``maze_v0``, with Farama's MiniGrid beside them.

Run::

    python -m benchmarks.bench_env

It writes ``benchmarks/results/env.json`` and ``benchmarks/results/env.md`` (with the
command, the commit and the machine). Each case is a full-size world with 1, 2 or 3
robots, with the camera off or at 128 x 512, played with random legal actions (drawn
from the action masks by a seeded generator, outside the timed region) and reset on
training seeds when an episode ends. Only ``env.step`` is timed; resets are timed
apart. The cases run interleaved, a time slice each per round, so a busy machine slows
them alike. MiniGrid (random actions, its default 7 x 7 view) is the reference point
when it is installed (``pip install minigrid``; the benchmark notes it otherwise).

The goals: at least 1,000 team steps/s with 3 robots and the camera at 128 x 512, and
at least 5,000 without the camera, on each world, at the env's default settings. The
3-robot camera cases also run with ``camera_threads=1`` (the default is 2), for
comparison.
"""

from __future__ import annotations

import argparse
import datetime
import statistics
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from benchmarks import RESULTS_DIR, provenance
from benchmarks.bench_grid import _git_commit
from mrlsp_env import make
from mrlsp_env.envs.model import Simulator
from mrlsp_env.io import atomic_write_json, atomic_write_text
from mrlsp_env.worlds import WORLD_KINDS

RESULTS = RESULTS_DIR
#: Training seeds (never the test maps 2000-2099).
FIRST_SEED = 1000
WORLDS = WORLD_KINDS
ROBOTS = (1, 2, 3)
CAMERA_PX = (128, 512)
MINIGRID_IDS = ("MiniGrid-Empty-16x16-v0", "MiniGrid-FourRooms-v0")
#: (camera on, goal in team steps/s) for 3 robots.
GOALS = {True: 1000.0, False: 5000.0}


@dataclass
class _Case(ABC):
    """One timed configuration and what has been measured of it so far."""

    name: str
    env: Any
    rng: np.random.Generator
    obs: Any = None
    next_seed: int = FIRST_SEED
    step_s: list[float] = field(default_factory=list)
    round_rates: list[float] = field(default_factory=list)
    reset_s: list[float] = field(default_factory=list)
    world: str | None = None
    robots: int | None = None
    camera: bool | None = None
    default_settings: bool = True

    def reset(self) -> None:
        start = time.perf_counter()
        self.obs = self._reset(self.next_seed)
        self.reset_s.append(time.perf_counter() - start)
        self.next_seed += 1

    @abstractmethod
    def _reset(self, seed: int) -> Any:
        """Reset the env of this case on ``seed``; return its observations."""

    def run(self, seconds: float) -> None:
        """Step for about ``seconds`` of wall time; record the step times."""
        times = []
        deadline = time.perf_counter() + seconds
        while time.perf_counter() < deadline:
            times.append(self._step())
        self.step_s.extend(times)
        self.round_rates.append(len(times) / sum(times))

    @abstractmethod
    def _step(self) -> float:
        """Take one step; return its wall time [s]."""


class _TeamCase(_Case):
    def _reset(self, seed: int) -> Any:
        observations, _ = self.env.reset(seed=seed)
        return observations

    def _step(self) -> float:
        env = self.env
        if not env.agents:
            self.reset()
        actions = {}
        for agent in env.agents:
            legal = np.flatnonzero(self.obs[agent]["action_mask"])
            actions[agent] = int(legal[self.rng.integers(len(legal))])
        start = time.perf_counter()
        self.obs, *_ = env.step(actions)
        return time.perf_counter() - start


class _GymCase(_Case):
    def _reset(self, seed: int) -> Any:
        return self.env.reset(seed=seed)

    def _step(self) -> float:
        action = int(self.rng.integers(self.env.action_space.n))
        start = time.perf_counter()
        _, _, terminated, truncated, _ = self.env.step(action)
        elapsed = time.perf_counter() - start
        if terminated or truncated:
            self.reset()
        return elapsed


def _team_cases() -> list[_TeamCase]:
    """Every world x team size x camera on/off, at the env's default settings otherwise.

    With 3 robots and the camera, the world is timed once more with ``camera_threads=1``
    (the default is 2), to show what the camera's thread pool buys on this machine.
    """
    specs = [
        (world, robots, camera, None)
        for world in WORLDS
        for camera in (False, True)
        for robots in ROBOTS
    ]
    specs += [(world, max(ROBOTS), True, 1) for world in WORLDS]
    cases = []
    for world, robots, camera, threads in specs:
        extra = {} if threads is None else {"camera_threads": threads}
        env = make(
            world,
            num_robots=robots,
            camera=camera,
            camera_height_px=CAMERA_PX[0],
            camera_width_px=CAMERA_PX[1],
            **extra,
        )
        name = f"{world}, {robots} robot{'s' if robots > 1 else ''}, " + (
            f"camera {CAMERA_PX[0]} x {CAMERA_PX[1]}" if camera else "no camera"
        )
        if camera:
            name += f", camera_threads={env.cfg.camera_threads}"
        cases.append(
            _TeamCase(
                name=name,
                env=env,
                rng=np.random.default_rng(robots),
                world=world,
                robots=robots,
                camera=camera,
                default_settings=threads is None,
            )
        )
    return cases


def _minigrid_cases() -> tuple[list[_GymCase], str | None]:
    try:
        import minigrid  # noqa: F401 - registers the MiniGrid ids with gymnasium
    except ImportError:
        return [], "MiniGrid is not installed (pip install minigrid): no reference timings"
    cases = [
        _GymCase(name=env_id, env=gymnasium.make(env_id), rng=np.random.default_rng(0))
        for env_id in MINIGRID_IDS
    ]
    return cases, None


def _breakdown(case: _TeamCase, repeats: int) -> dict[str, float]:
    """Median microseconds of the pure model's parts on the case's current state."""
    env = case.env
    sim = Simulator(env.cfg, env.world.resolution_m)
    world, state = env.world, env.sim_state
    actions = np.zeros(env.cfg.num_robots, dtype=np.int64)
    parts = {
        "simulator_step": lambda: sim.step(world, state, actions),
        "action_masks": lambda: sim.action_masks(state),
    }
    if env.cfg.camera:
        parts["panoramas"] = lambda: sim.panoramas(world, state)
    out = {}
    for name, fn in parts.items():
        fn()
        samples = []
        for _ in range(repeats):
            start = time.perf_counter()
            fn()
            samples.append(time.perf_counter() - start)
        out[name] = 1e6 * statistics.median(samples)
    return out


def _summary(case: _Case) -> dict[str, Any]:
    steps = len(case.step_s)
    total = sum(case.step_s)
    out: dict[str, Any] = {
        "name": case.name,
        "steps": steps,
        # The headline is the median over rounds: robust to a burst of load on the machine.
        "steps_per_s": statistics.median(case.round_rates),
        "overall_steps_per_s": steps / total,
        "round_steps_per_s": {
            "min": min(case.round_rates),
            "max": max(case.round_rates),
        },
        "step_us": {
            "median": 1e6 * statistics.median(case.step_s),
            "p99": 1e6 * float(np.quantile(case.step_s, 0.99)),
        },
        # The first reset is a warm-up; later ones happen when episodes end.
        "resets": len(case.reset_s),
        "reset_ms_mean": 1e3 * statistics.fmean(case.reset_s),
    }
    if case.world is not None:
        out.update(
            world=case.world,
            robots=case.robots,
            camera=case.camera,
            camera_threads=case.env.cfg.camera_threads if case.camera else None,
            default_settings=case.default_settings,
        )
    return out


def run(seconds: float, rounds: int) -> dict[str, Any]:
    """Time every case for ``rounds`` interleaved slices of ``seconds`` each."""
    team = _team_cases()
    reference, note = _minigrid_cases()
    cases: list[_Case] = [*team, *reference]
    for case in cases:
        case.reset()
        case.run(min(0.2, seconds))  # warm-up: caches, first allocations
        case.step_s.clear()
        case.round_rates.clear()
    for _ in range(rounds):
        for case in cases:
            case.run(seconds)
    team_results = [_summary(case) for case in team]
    for result, case in zip(team_results, team, strict=True):
        if case.robots == max(ROBOTS):
            result["breakdown_us"] = _breakdown(case, repeats=50)
    goals = []
    for result in team_results:
        if result["robots"] == 3 and result["default_settings"]:
            goal = GOALS[result["camera"]]
            goals.append(
                {
                    "case": result["name"],
                    "goal_steps_per_s": goal,
                    "steps_per_s": result["steps_per_s"],
                    "met": result["steps_per_s"] >= goal,
                }
            )
    return {
        "settings": {"slice_s": seconds, "rounds": rounds, "camera_px": list(CAMERA_PX)},
        "cases": team_results,
        "minigrid": [_summary(case) for case in reference],
        "minigrid_note": note,
        "goals": goals,
    }


def _machine() -> str:
    return provenance.machine("numpy", "pettingzoo", "gymnasium", "minigrid")


def _markdown(result: dict[str, Any]) -> str:
    s = result["settings"]
    lines = [
        "# Environment throughput benchmark",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']}",
        "",
        f"Full-size worlds, random legal actions, {s['rounds']} interleaved rounds of"
        f" {s['slice_s']:g} s per case; only `env.step` is timed (resets apart).",
        "",
        "## Team steps per second",
        "",
        "Team steps/s is the median over rounds; overall is all steps over all step time.",
        "",
        "| case | team steps/s | rounds min-max | overall | step median [us] | step p99 [us] |"
        " resets | reset mean [ms] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for c in result["cases"]:
        r = c["round_steps_per_s"]
        lines.append(
            f"| {c['name']} | {c['steps_per_s']:,.0f} | {r['min']:,.0f}-{r['max']:,.0f} |"
            f" {c['overall_steps_per_s']:,.0f} | {c['step_us']['median']:,.0f} |"
            f" {c['step_us']['p99']:,.0f} | {c['resets']} | {c['reset_ms_mean']:.1f} |"
        )
    lines += [
        "",
        "## Goals (3 robots, default settings, median over rounds)",
        "",
        "| case | goal | measured | |",
        "|---|---:|---:|---|",
    ]
    for g in result["goals"]:
        lines.append(
            f"| {g['case']} | {g['goal_steps_per_s']:,.0f} | {g['steps_per_s']:,.0f} |"
            f" {'met' if g['met'] else 'MISSED'} |"
        )
    lines += [
        "",
        "## Where a 3-robot step goes (pure model, median [us])",
        "",
        "Each part timed alone on the case's last state (warm caches, so a little faster than"
        " inside `env.step`).",
        "",
        "| case | env.step | simulator step | action masks | panoramas |",
        "|---|---:|---:|---:|---:|",
    ]
    for c in result["cases"]:
        b = c.get("breakdown_us")
        if b:
            pano = f"{b['panoramas']:,.0f}" if "panoramas" in b else "-"
            lines.append(
                f"| {c['name']} | {c['step_us']['median']:,.0f} | {b['simulator_step']:,.0f} |"
                f" {b['action_masks']:,.0f} | {pano} |"
            )
    lines += ["", "## Reference: Farama MiniGrid (one agent, random actions)", ""]
    if result["minigrid"]:
        lines += ["| env | steps/s | step median [us] |", "|---|---:|---:|"]
        for c in result["minigrid"]:
            lines.append(
                f"| {c['name']} | {c['steps_per_s']:,.0f} | {c['step_us']['median']:,.1f} |"
            )
    else:
        lines.append(result["minigrid_note"])
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and write its results; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=0.5, help="time slice per case per round")
    parser.add_argument("--rounds", type=int, default=10, help="interleaved rounds")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    result = {
        "command": "python -m benchmarks.bench_env"
        + "".join(f" {a}" for a in (sys.argv[1:] if argv is None else argv)),
        "commit": _git_commit(),
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": _machine(),
        **run(args.seconds, args.rounds),
    }
    atomic_write_json(args.out / "env.json", result)
    atomic_write_text(args.out / "env.md", _markdown(result))
    sys.stdout.write(_markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
