"""A soak: thousands of episodes in one process, counting exceptions and memory growth.

Run::

    python -m benchmarks.soak            # about 25 minutes on two busy cores

It plays three phases one after the other, all in this process (so memory growth means
something), and writes ``benchmarks/results/soak.json`` and ``benchmarks/results/soak.md``
(with the command, commit, machine, date and wall time):

1. ``small_random``: 10,000 episodes on the small test-size worlds with random legal
   actions (drawn uniformly from each robot's action mask by a numpy generator seeded
   with the phase and episode number), the camera on at 32 x 128 with one thread, at most
   100 steps (``--max-cycles-small``);
2. ``full_random``: 500 such episodes on the full-size worlds, the default camera, at
   most 200 steps;
3. ``planner``: 200 episodes of the learned planners, ``lsa_lsp`` and ``mrlsp`` in turn,
   on the full-size worlds, at most 150 steps, each built and played as the leaderboard
   plays one (:func:`benchmarks.episode.run_episode`: a new env and planner per episode).

Every phase cycles through both worlds and 1-3 robots; the random phases play the
training maps (1000-1499) and reuse one env per world x team size (reset on each
episode, as a trainer does), the planner phase the validation maps (1500-1599). An
exception in an episode ends that episode, not the run: it counts as a crash (with the
stage it came from, and the first few with their message and traceback tail), as an
unexpected exception too when the env or the planner raised it (every stage but the
soak's own draw from the action masks), and the episode's env is built again. Python
warnings are counted (each distinct one once per place it comes from). A hard crash (a
segfault, an abort) would kill the process, so the results are written atomically
before and after each phase: a phase left ``running`` in them is one the process died in.

Memory is the resident set size (RSS, ``/proc/self/statm``), read after ``gc.collect()``
at each phase boundary and after each tenth of a phase, and read again after glibc's
``malloc_trim(0)`` ("in use": without the free pages that the C heap keeps, which come
and go by tens of MB between planner episodes and would swamp a leak). Short episodes
of each phase's kind run first as a warm-up (imports, the networks' weights, first
allocations); growth counts from the readings after it. The acceptance (tracker issue
18): no crash and no unexpected exception in all 10,700 episodes, and memory growth in
use (RSS where there is no ``malloc_trim``) under 50 MB. The exit code is 0 when it
passed, 1 otherwise.
"""

from __future__ import annotations

import argparse
import ctypes
import datetime
import gc
import os
import resource
import sys
import time
import warnings
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import RESULTS_DIR, leaderboard, provenance
from benchmarks.bench_grid import _git_commit
from benchmarks.episode import EpisodeSpec, run_episode
from benchmarks.episode import _error as error_record
from benchmarks.soak_report import MD_NAME, markdown, write_results
from mrlsp_env import make
from mrlsp_env.progress import progress_bar
from mrlsp_env.seeds import TRAIN_SEEDS, VALIDATION_SEEDS
from mrlsp_env.worlds import WORLD_KINDS

ROBOTS = (1, 2, 3)
PLANNERS = ("lsa_lsp", "mrlsp")
#: The small phase's camera: small and single-threaded, so 10,000 episodes stay quick.
SMALL_CAMERA = {"camera_height_px": 32, "camera_width_px": 128, "camera_threads": 1}
#: The acceptance's bound on RSS growth over the soak [MB].
MEMORY_LIMIT_MB = 50.0
#: Exceptions and warnings kept in full per phase (all are counted).
KEPT = 5
#: RSS readings along a phase (after every tenth of its episodes).
RSS_SAMPLES = 10
#: Steps of the warm-up episodes.
WARMUP_CYCLES = 3
_MB = 2**20


@dataclass(frozen=True)
class SoakSettings:
    """What the soak plays.

    Attributes:
        small_episodes: Random-action episodes on the small worlds (phase 1).
        full_episodes: Random-action episodes on the full-size worlds (phase 2).
        planner_episodes: Learned-planner episodes on the full-size worlds (phase 3).
        max_cycles_small: Step limit of phase 1's episodes.
        max_cycles_full: Step limit of phase 2's episodes.
        max_cycles_planner: Step limit of phase 3's episodes.
        progress: Show a progress bar per phase (only when stderr is a terminal).
    """

    small_episodes: int = 10_000
    full_episodes: int = 500
    planner_episodes: int = 200
    max_cycles_small: int = 100
    max_cycles_full: int = 200
    max_cycles_planner: int = 150
    progress: bool = True


@dataclass(frozen=True)
class Phase:
    """One phase of the soak.

    Attributes:
        name: Key in the results (``small_random``, ``full_random``, ``planner``).
        title: Heading in the Markdown page.
        episodes: Episodes to play.
        max_cycles: Step limit per episode.
        small: Small test-size worlds.
        seeds: The maps, cycled through.
        camera: Env keyword arguments of the camera (random phases only).
        planners: The planners, in turn (empty: random legal actions).
    """

    name: str
    title: str
    episodes: int
    max_cycles: int
    small: bool
    seeds: range
    camera: Mapping[str, Any] = field(default_factory=dict)
    planners: tuple[str, ...] = ()

    def episode(self, i: int) -> tuple[str, int, int, str | None]:
        """``(world, robots, seed, planner)`` of episode ``i``: every mix within 12 episodes."""
        step = len(self.planners) or 1
        planner = self.planners[i % step] if self.planners else None
        world = WORLD_KINDS[(i // step) % len(WORLD_KINDS)]
        robots = ROBOTS[(i // (step * len(WORLD_KINDS))) % len(ROBOTS)]
        return world, robots, self.seeds[i % len(self.seeds)], planner


def phases(settings: SoakSettings) -> list[Phase]:
    """The three phases of ``settings``."""
    return [
        Phase(
            "small_random",
            "Phase 1: random legal actions, small worlds",
            settings.small_episodes,
            settings.max_cycles_small,
            small=True,
            seeds=TRAIN_SEEDS,
            camera={"camera": True, **SMALL_CAMERA},
        ),
        Phase(
            "full_random",
            "Phase 2: random legal actions, full-size worlds",
            settings.full_episodes,
            settings.max_cycles_full,
            small=False,
            seeds=TRAIN_SEEDS,
            camera={"camera": True},
        ),
        Phase(
            "planner",
            "Phase 3: learned planners, full-size worlds",
            settings.planner_episodes,
            settings.max_cycles_planner,
            small=False,
            seeds=VALIDATION_SEEDS,
            planners=PLANNERS,
        ),
    ]


def rss_mb() -> float:
    """Resident set size of this process [MB] (``/proc/self/statm``).

    Where ``/proc`` is missing (macOS) it falls back to the peak RSS, an upper bound.
    """
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / _MB
    except (OSError, ValueError, IndexError):
        return peak_rss_mb()


def peak_rss_mb() -> float:
    """Peak resident set size of this process so far [MB]."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (_MB if sys.platform == "darwin" else 2**10)  # bytes on macOS, else kB


def _malloc_trim() -> Callable[[int], int] | None:
    """The C library's ``malloc_trim`` (glibc), or ``None`` where it has none (macOS, musl)."""
    try:
        return ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return None


_TRIM = _malloc_trim()


def memory_reading() -> tuple[float, float | None]:
    """``(RSS, RSS after malloc_trim)`` [MB], both after ``gc.collect()``.

    The first is the RSS as it stands; the second the RSS once the C heap has handed its
    free pages back to the system (``None`` without glibc): what is still in use, without
    the free memory that the allocator keeps, which comes and goes by tens of MB from
    one episode to the next when planners run.
    """
    gc.collect()
    raw = rss_mb()
    if _TRIM is None:
        return raw, None
    _TRIM(0)
    return raw, rss_mb()


def _growth(start: float | None, end: float | None) -> float | None:
    return None if start is None or end is None else end - start


@dataclass
class _Tally:
    """What a phase has counted so far."""

    episodes: int = 0
    steps: int = 0
    successes: int = 0
    #: Episodes an exception ended, any kind.
    crashes: int = 0
    #: Of those, the exceptions raised inside the env or the planner.
    unexpected_exceptions: int = 0
    stages: Counter[str] = field(default_factory=Counter)
    errors: list[dict[str, Any]] = field(default_factory=list)
    warnings: int = 0
    warning_examples: list[str] = field(default_factory=list)
    mix: Counter[str] = field(default_factory=Counter)
    #: ``[episodes played, RSS, RSS after malloc_trim]`` [MB] at each tenth of the phase.
    rss_samples: list[list[float | None]] = field(default_factory=list)

    def failed(self, error: Mapping[str, Any], stage: str, where: Mapping[str, Any]) -> None:
        self.crashes += 1
        # "actions" is the soak's own sampling from the masks; every other stage is a
        # call into the env or the planner.
        self.unexpected_exceptions += stage != "actions"
        self.stages[stage] += 1
        if len(self.errors) < KEPT:
            self.errors.append({**where, "stage": stage, **error})

    def warned(self, message: warnings.WarningMessage) -> None:
        self.warnings += 1
        if len(self.warning_examples) < KEPT:
            self.warning_examples.append(
                f"{message.category.__name__}: {message.message} "
                f"({Path(message.filename).name}:{message.lineno})"
            )


def _random_actions(observations: Mapping[str, Any], agents: Sequence[str], rng: Any) -> dict:
    actions = {}
    for agent in agents:
        legal = np.flatnonzero(observations[agent]["action_mask"])
        if not len(legal):
            raise RuntimeError(f"{agent}'s action mask allows no action")
        actions[agent] = int(legal[rng.integers(len(legal))])
    return actions


def _play_random(phase: Phase, index: int, i: int, envs: dict, tally: _Tally) -> None:
    world, robots, seed, _ = phase.episode(i)
    rng = np.random.default_rng((index, i))
    stage = "make"
    try:
        env = envs.get((world, robots))
        if env is None:
            env = envs[(world, robots)] = make(
                world,
                small=phase.small,
                num_robots=robots,
                max_cycles=phase.max_cycles,
                **phase.camera,
            )
        stage = "reset"
        observations, infos = env.reset(seed=seed)
        agents = list(env.possible_agents)
        while env.agents:
            stage = "actions"
            actions = _random_actions(observations, env.agents, rng)
            stage = "step"
            observations, _, _, _, infos = env.step(actions)
            tally.steps += 1
        tally.successes += bool(infos[agents[0]]["success"])
    except Exception as err:  # counted and kept: the soak goes on
        tally.failed(
            error_record(err), stage, {"episode": i, "world": world, "robots": robots, "seed": seed}
        )
        env = envs.pop((world, robots), None)
        if env is not None:
            env.close()


def _play_planner(phase: Phase, i: int, tally: _Tally) -> None:
    world, robots, seed, planner = phase.episode(i)
    spec = EpisodeSpec(world, str(planner), robots, seed, {"max_cycles": phase.max_cycles})
    record = run_episode(spec)
    tally.steps += record["steps"]
    tally.successes += bool(record["success"])
    if record["error"] is not None:
        where = {"episode": i, "world": world, "robots": robots, "seed": seed, "planner": planner}
        tally.failed(record["error"], "episode", where)


def _play(phase: Phase, index: int, episodes: Sequence[int], tally: _Tally, bar: Any) -> None:
    """Play ``episodes`` of ``phase`` into ``tally``, counting the warnings they raise."""
    envs: dict[tuple[str, int], Any] = {}
    samples = set(np.linspace(0, len(episodes), RSS_SAMPLES + 1).round().astype(int)[1:])
    with warnings.catch_warnings():
        # Each distinct warning once per place it comes from (the default filter), all
        # routed to the tally instead of stderr.
        warnings.simplefilter("default")
        warnings.showwarning = lambda *a, **k: tally.warned(warnings.WarningMessage(*a, **k))
        try:
            for i in episodes:
                world, robots, _, planner = phase.episode(i)
                tally.mix[f"{world} {robots}" + (f" {planner}" if planner else "")] += 1
                if phase.planners:
                    _play_planner(phase, i, tally)
                else:
                    _play_random(phase, index, i, envs, tally)
                tally.episodes += 1
                bar.update(1)
                if tally.episodes in samples:
                    raw, trimmed = memory_reading()
                    tally.rss_samples.append([tally.episodes, raw, trimmed])
        finally:
            for env in envs.values():
                env.close()


class _NoBar:
    def update(self, n: int) -> None:
        """Nothing to show."""


def warm_up(settings: SoakSettings) -> None:
    """Short episodes of each phase that will run, not counted: imports, weights, caches.

    The random phases play every world x team size (the envs they keep, one each), the
    planner phase each planner on each world.
    """
    for index, phase in enumerate(phases(settings)):
        if phase.episodes:
            mixes = len(phase.planners) or len(ROBOTS)
            episodes = range(mixes * len(WORLD_KINDS))
            _play(replace(phase, max_cycles=WARMUP_CYCLES), index, episodes, _Tally(), _NoBar())


def _camera_text(phase: Phase) -> str:
    if phase.planners:
        return "on at the default size when the planner reads it"
    size = {k: v for k, v in phase.camera.items() if k != "camera"}
    if not size:
        return "on at the default size"
    return ", ".join(f"{k}={v}" for k, v in size.items())


def run_soak(
    settings: SoakSettings,
    write: Callable[[dict[str, Any]], None] = lambda result: None,
) -> dict[str, Any]:
    """Play the soak; ``write(result)`` is called before and after each phase.

    Returns:
        The JSON-ready result: ``settings``, ``phases`` (one record per phase: counts,
        throughput, RSS at its start and end, the first exceptions), ``memory`` and
        ``totals`` with the acceptance.
    """
    started = time.perf_counter()
    before, _ = memory_reading()
    warm_up(settings)
    baseline, baseline_trimmed = memory_reading()
    memory: dict[str, Any] = {
        "source": "/proc/self/statm" if os.path.exists("/proc/self/statm") else "peak RSS",
        "malloc_trim": _TRIM is not None,
        "limit_mb": MEMORY_LIMIT_MB,
        "before_warmup_mb": before,
        "baseline_mb": baseline,
        "baseline_trimmed_mb": baseline_trimmed,
        "warmup_s": time.perf_counter() - started,
    }
    result: dict[str, Any] = {
        "settings": asdict(settings),
        "memory": memory,
        "phases": {},
        "complete": False,
    }
    for index, phase in enumerate(phases(settings)):
        record: dict[str, Any] = {
            "title": phase.title,
            "status": "running",
            "max_cycles": phase.max_cycles,
            "small": phase.small,
            "seeds": f"{phase.seeds.start}-{phase.seeds.stop - 1}",
            "camera": _camera_text(phase),
            "planners": list(phase.planners),
            "episodes_planned": phase.episodes,
        }
        record["rss_start_mb"], record["trimmed_start_mb"] = memory_reading()
        result["phases"][phase.name] = record
        write(result)
        tally = _Tally()
        phase_started = time.perf_counter()
        bar = progress_bar(phase.episodes, phase.name, "episode", settings.progress)
        try:
            _play(phase, index, range(phase.episodes), tally, bar)
        except KeyboardInterrupt:
            record["status"] = "interrupted"
            write(result)
            raise
        finally:
            bar.close()
        wall_s = time.perf_counter() - phase_started
        record.update(
            status="done",
            episodes=tally.episodes,
            steps=tally.steps,
            successes=tally.successes,
            crashes=tally.crashes,
            unexpected_exceptions=tally.unexpected_exceptions,
            crash_stages=dict(tally.stages),
            first_exceptions=tally.errors,
            warnings=tally.warnings,
            first_warnings=tally.warning_examples,
            mix=dict(sorted(tally.mix.items())),
            rss_samples_mb=tally.rss_samples,
            wall_s=wall_s,
            episodes_per_s=tally.episodes / wall_s if wall_s > 0 else None,
            steps_per_s=tally.steps / wall_s if wall_s > 0 else None,
        )
        record["rss_end_mb"], record["trimmed_end_mb"] = memory_reading()
        record["rss_growth_mb"] = record["rss_end_mb"] - record["rss_start_mb"]
        record["trimmed_growth_mb"] = _growth(record["trimmed_start_mb"], record["trimmed_end_mb"])
        write(result)
    memory["end_mb"], memory["end_trimmed_mb"] = memory_reading()
    memory["peak_mb"] = peak_rss_mb()
    memory["raw_growth_mb"] = memory["end_mb"] - baseline
    memory["trimmed_growth_mb"] = _growth(baseline_trimmed, memory["end_trimmed_mb"])
    # The acceptance reads the memory in use: after malloc_trim where there is one.
    memory["growth_mb"] = (
        memory["raw_growth_mb"]
        if memory["trimmed_growth_mb"] is None
        else memory["trimmed_growth_mb"]
    )
    memory["passed"] = memory["growth_mb"] < MEMORY_LIMIT_MB
    done = result["phases"].values()
    totals = {
        key: sum(p[key] for p in done)
        for key in ("episodes", "steps", "crashes", "unexpected_exceptions", "warnings")
    }
    totals["wall_s"] = time.perf_counter() - started
    totals["passed"] = (
        totals["crashes"] == 0 and totals["unexpected_exceptions"] == 0 and memory["passed"]
    )
    result.update(totals=totals, complete=True)
    write(result)
    return result


def build_parser() -> argparse.ArgumentParser:
    """The argument parser."""
    defaults = SoakSettings()
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.soak", description=__doc__.split("\n")[0], allow_abbrev=False
    )
    for name, help_text in (
        ("small_episodes", "random-action episodes on the small worlds"),
        ("full_episodes", "random-action episodes on the full-size worlds"),
        ("planner_episodes", "learned-planner episodes on the full-size worlds"),
        ("max_cycles_small", "step limit of the small worlds' episodes"),
        ("max_cycles_full", "step limit of the full-size random episodes"),
        ("max_cycles_planner", "step limit of the planner episodes"),
    ):
        default = getattr(defaults, name)
        parser.add_argument(
            "--" + name.replace("_", "-"),
            type=int,
            default=default,
            help=f"{help_text} ({default})",
        )
    parser.add_argument("--out", type=Path, default=RESULTS_DIR, help="results folder")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    provenance.add_allow_dirty_argument(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the soak and write its results; returns 0 when it passed, 1 otherwise."""
    parser = build_parser()
    args = parser.parse_args(argv)
    counts = (args.small_episodes, args.full_episodes, args.planner_episodes)
    cycles = (args.max_cycles_small, args.max_cycles_full, args.max_cycles_planner)
    if min(counts) < 0 or min(cycles) < 1:
        parser.error("episode counts must be >= 0 and step limits >= 1")
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    settings = SoakSettings(*counts, *cycles, progress=not args.no_progress)
    head = {
        "command": "python -m benchmarks.soak"
        + "".join(f" {a}" for a in (sys.argv[1:] if argv is None else argv)),
        "commit": _git_commit(),
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": leaderboard.machine(),
    }
    try:
        result = run_soak(settings, lambda partial: write_results(args.out, {**head, **partial}))
    except KeyboardInterrupt:
        sys.stderr.write(f"interrupted; partial results in {args.out / MD_NAME}\n")
        return 130
    sys.stdout.write(markdown({**head, **result}))
    return 0 if result["totals"]["passed"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
