r"""Run the leaderboard: planners x team sizes x seeds x worlds, in parallel and resumably.

Run::

    python -m benchmarks.run --worlds office maze --planners known_map optimistic \\
        --robots 1 2 3 --seeds 2000-2099 --workers 2

(also installed as ``mrlsp-bench``). Each episode builds its own env (camera off unless
the planner sets ``needs_camera``) in a worker process and appends one JSON line to
``OUT/results.jsonl`` as soon as it finishes (flushed and fsynced), so a killed run
loses at most the episodes in flight: start the same command again and it runs only
the episodes that are missing. ``OUT/config.json`` holds the settings that change
results (world sizes, step limit, env settings); a run whose settings differ from the
stored ones stops with an error instead of mixing results. When the episodes are done,
:mod:`benchmarks.leaderboard` writes ``LEADERBOARD.md``, ``leaderboard.csv``,
``paired.csv``, the scatter plots, ``TIMING.md`` and ``run_info.json`` (command,
commit, machine), and the command prints a compact table (success, mean and median cost
counting every episode, ratio to known map). ``--quick`` is a preset that finishes in a
few minutes on two cores: the full-size worlds, every planner, 1-3 robots, on the first
test seeds (``QUICK_SEEDS``), into ``benchmarks/results/leaderboard_quick``. ``--small``
plays the small test-size worlds (for tests). ``--video WORLD PLANNER ROBOTS SEED``
records one episode's video instead of running the leaderboard.

``--backend ray`` runs the episodes as Ray tasks instead of local worker processes
(``pip install -e ".[ray]"``): on a new local Ray instance, or on a cluster with
``--address auto`` (or ``ray://HEAD:10001``); see ``docs/ray_cluster.md``. The results
come back to this process, which alone writes the files, so the output is the same
(timing fields aside) whichever backend ran it. Ctrl-C (SIGINT) stops a run cleanly:
the finished episodes are on disk and the same command resumes.

A planner that raises is recorded with its error (type, message, traceback tail) and
the run goes on; the leaderboard counts such an episode as a failure.

Into ``benchmarks/results/`` a run writes only from a git tree without uncommitted
changes to tracked files, unless ``--allow-dirty`` is given (:mod:`benchmarks.provenance`);
``run_info.json`` records the commit and, for a dirty tree, a SHA-256 of ``git diff HEAD``.

The runner's parts, from the bottom up: :mod:`benchmarks.records` (the results folder),
:mod:`benchmarks.episode` (one episode in a worker) and this module (the settings, the
run and the command line), which ends a run with :func:`benchmarks.leaderboard.write_all`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import pickle
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from tqdm import tqdm

from benchmarks import RESULTS_DIR, leaderboard, provenance, report
from benchmarks.episode import EpisodeSpec, PlannerFactory, record_video, run_episode
from benchmarks.records import (
    CONFIG_FILE,
    FORMAT_VERSION,
    RESULTS_FILE,
    append_record,
    check_config,
    load_results,
    record_key,
    write_sorted,
)

# Imported from here before the runner was split (issue 17).
from benchmarks.records import TIMING_FIELDS as TIMING_FIELDS
from mrlsp_env.backends import add_backend_arguments, check_backend, map_unordered
from mrlsp_env.maps import generator_version
from mrlsp_env.seeds import TEST_SEEDS_TEXT, parse_seeds
from mrlsp_env.worlds import WORLD_KINDS
from mrlsp_env.worlds import spec as world_spec

log = logging.getLogger("benchmarks.run")

#: The world kinds the runner plays (:mod:`mrlsp_env.worlds`).
WORLDS: tuple[str, ...] = WORLD_KINDS
DEFAULT_OUT = RESULTS_DIR / "leaderboard"
DEFAULT_SMALL_OUT = RESULTS_DIR / "leaderboard_small"
DEFAULT_QUICK_OUT = RESULTS_DIR / "leaderboard_quick"
TEST_SEEDS = TEST_SEEDS_TEXT
#: Seeds of ``--quick``: the first test seeds, as many as fit in about 5 minutes on two
#: cores with every planner at full size (the README gives the measured time).
QUICK_SEEDS = "2000-2001"
#: The cells a planner is limited to by default in ``--quick`` and ``benchmarks.full``
#: (``Settings.only``): the paper runs MR-LSP with 100,000 samples only in the office
#: with 3 robots.
PAPER_ONLY: tuple[tuple[str, str, int], ...] = (("mrlsp_100k", "office", 3),)


def _help(text: str) -> dict[str, str]:
    """Field metadata holding a setting's help text (the CLI's ``--help`` reads it)."""
    return {"help": text}


@dataclass(frozen=True)
class Settings:
    """Settings of one leaderboard run (the command-line arguments)."""

    worlds: tuple[str, ...] = field(
        default=("office", "maze"),
        metadata=_help("Worlds to play, from ``office`` and ``maze``."),
    )
    planners: tuple[str, ...] = field(
        default=(),
        metadata=_help(
            "Planner names from ``agents.registry.PLANNERS``; empty means every registered one."
        ),
    )
    robots: tuple[int, ...] = field(
        default=(1, 2, 3),
        metadata=_help("Team sizes."),
    )
    seeds: str = field(
        default=TEST_SEEDS,
        metadata=_help(
            "World seeds, as ranges and lists like ``2000-2099`` or ``2000,2005`` (test maps)."
        ),
    )
    only: tuple[tuple[str, str, int], ...] = field(
        default=(),
        metadata=_help(
            "Cells ``(PLANNER, WORLD, ROBOTS)`` that limit a planner: a planner named here "
            "plays only its listed world x team size cells (of those run), e.g. ``--only "
            "mrlsp_100k office 3``; repeat for more cells. Other planners play every cell."
        ),
    )
    workers: int = field(
        default=2,
        metadata=_help(
            "Worker processes; 0 runs the episodes in this process (for debugging). With "
            "``--backend ray`` and no ``--address``, the CPUs of the local Ray instance it "
            "starts (0: Ray's choice: a ``ray start`` cluster on this machine, else every "
            "CPU)."
        ),
    )
    backend: str = field(
        default="local",
        metadata=_help(
            "Where episodes run: ``local`` (worker processes here) or ``ray`` (Ray tasks; "
            '``pip install -e ".[ray]"``). Results do not depend on it.'
        ),
    )
    address: str | None = field(
        default=None,
        metadata=_help(
            "Ray address with ``--backend ray``: ``auto`` or ``ray://HOST:10001`` for a "
            "cluster; by default a new local Ray instance of ``--workers`` CPUs."
        ),
    )
    out: Path | None = field(
        default=None,
        metadata=_help(
            "Results folder; ``benchmarks/results/leaderboard`` by default "
            "(``leaderboard_small`` with ``--small``, ``leaderboard_quick`` with "
            "``--quick``)."
        ),
    )
    max_cycles: int | None = field(
        default=None,
        metadata=_help("Step limit of every episode; the env's default (2500) when not given."),
    )
    small: bool = field(
        default=False,
        metadata=_help("Play the small test-size worlds (fast; for tests)."),
    )
    quick: bool = field(
        default=False,
        metadata=_help(
            "Preset that finishes in minutes: full-size worlds on the first test seeds "
            "(``QUICK_SEEDS``) unless ``--seeds`` is given, and ``mrlsp_100k`` only in the "
            "office with 3 robots unless ``--only`` is given; with ``--small``, the small "
            "worlds."
        ),
    )
    video: tuple[str, str, int, int] | None = field(
        default=None,
        metadata=_help("Record one episode's video instead: ``WORLD PLANNER ROBOTS SEED``."),
    )
    progress: bool = field(
        default=True,
        metadata=_help("Show a progress bar (only when stderr is a terminal)."),
    )
    allow_dirty: bool = field(
        default=False,
        metadata=_help(
            "Write into ``benchmarks/results/`` from a git tree with uncommitted changes to "
            "tracked files, recording a SHA-256 of ``git diff HEAD`` in ``run_info.json``."
        ),
    )

    @property
    def small_worlds(self) -> bool:
        """Whether the run plays the small worlds."""
        return self.small

    @property
    def out_dir(self) -> Path:
        """The results folder."""
        if self.out is not None:
            return Path(self.out)
        if self.small_worlds:
            return DEFAULT_SMALL_OUT
        return DEFAULT_QUICK_OUT if self.quick else DEFAULT_OUT


# ---- planners -------------------------------------------------------------------------


def registered_planners() -> dict[str, PlannerFactory]:
    """Return ``agents.registry.PLANNERS`` (name -> factory)."""
    try:
        from agents import registry
    except ImportError as err:
        raise RuntimeError(
            f"the planner registry agents.registry cannot be imported ({err}); "
            "install the package with `pip install -e .` from the repository root"
        ) from err
    return dict(registry.PLANNERS)


def check_names(kind: str, names: Iterable[str], allowed: Iterable[str]) -> tuple[str, ...]:
    """Return ``names`` as a tuple, or raise ``ValueError`` listing the allowed names."""
    names, allowed = tuple(names), sorted(allowed)
    unknown = [n for n in names if n not in allowed]
    if unknown:
        raise ValueError(f"unknown {kind} {unknown}; allowed: {allowed}")
    if len(set(names)) != len(names):
        raise ValueError(f"{kind} {list(names)} name one twice; give each once")
    return names


def _picklable(factory: PlannerFactory) -> PlannerFactory | None:
    """The factory itself when it can travel to a worker process, else ``None``."""
    try:
        pickle.dumps(factory)
    except (pickle.PicklingError, AttributeError, TypeError):
        return None
    return factory


# ---- the run --------------------------------------------------------------------------


def run_config(settings: Settings) -> dict[str, Any]:
    """The settings that change episode results, as stored in ``config.json``."""
    env = {
        world: {
            **(world_spec(world).small_env_kwargs if settings.small_worlds else {}),
            **({} if settings.max_cycles is None else {"max_cycles": settings.max_cycles}),
        }
        for world in WORLDS
    }
    return {
        "format": FORMAT_VERSION,
        "small_worlds": settings.small_worlds,
        "env": env,
        # Results on worlds of another generator version are never mixed in.
        "world_versions": {world: generator_version(world) for world in WORLDS},
    }


def episode_specs(settings: Settings, planners: Mapping[str, PlannerFactory]) -> list[EpisodeSpec]:
    """Every episode of ``settings``, checked, in a fixed order."""
    worlds = check_names("worlds", settings.worlds, WORLDS)
    names = check_names("planners", settings.planners or sorted(planners), planners)
    robots = tuple(settings.robots)
    for n in robots:
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 8:
            raise ValueError(f"robots must be integers from 1 to 8, got {list(robots)}")
    if len(set(robots)) != len(robots):
        raise ValueError(f"robots {list(robots)} name one team size twice")
    seeds = parse_seeds(settings.seeds)
    only = check_only(settings.only, planners)
    env = run_config(settings)["env"]
    factories = {name: _picklable(planners[name]) for name in names}
    return [
        EpisodeSpec(w, p, r, s, env[w], settings.small_worlds, factories[p])
        for w in worlds
        for p in names
        for r in robots
        if p not in only or (w, r) in only[p]
        for s in seeds
    ]


def check_only(
    only: Iterable[Sequence[Any]], planners: Mapping[str, PlannerFactory]
) -> dict[str, set[tuple[str, int]]]:
    """``Settings.only`` as planner -> allowed ``(world, robots)``; ``ValueError`` if malformed."""
    cells: dict[str, set[tuple[str, int]]] = {}
    for entry in only:
        if len(entry) != 3:
            raise ValueError(f"only: each entry is (PLANNER, WORLD, ROBOTS), got {entry!r}")
        planner, world, robots = entry
        check_names("planners", [planner], planners)
        check_names("worlds", [world], WORLDS)
        if isinstance(robots, bool) or not isinstance(robots, int) or not 1 <= robots <= 8:
            raise ValueError(f"only: ROBOTS must be an integer from 1 to 8, got {robots!r}")
        cells.setdefault(planner, set()).add((world, robots))
    return cells


def run_benchmark(
    settings: Settings,
    planners: Mapping[str, PlannerFactory] | None = None,
    command: str | None = None,
) -> Path:
    """Run (or resume) the episodes of ``settings`` and write the leaderboard.

    Args:
        settings: What to run.
        planners: Name -> planner factory; ``agents.registry.PLANNERS`` by default.
        command: The command line, for ``run_info.json``.

    Returns:
        The results folder.

    Raises:
        ValueError: Unknown names, malformed seeds, or a folder of other settings.
        benchmarks.provenance.DirtyTreeError: ``out`` is under ``benchmarks/results/``,
            the git tree is dirty and ``settings.allow_dirty`` is false (a ``ValueError``).
        RuntimeError: ``backend="ray"`` without Ray installed.
        KeyboardInterrupt: Ctrl-C; the episodes finished so far are in
            ``results.jsonl`` and the same call resumes.
    """
    check_backend(settings.backend, settings.workers, settings.address)
    if settings.max_cycles is not None and settings.max_cycles < 1:
        raise ValueError(f"max_cycles must be a positive integer, got {settings.max_cycles}")
    planners = registered_planners() if planners is None else planners
    specs = episode_specs(settings, planners)
    out = settings.out_dir
    source = provenance.check_clean(out, settings.allow_dirty)
    config = run_config(settings)
    check_config(out, config)
    results_path = out / RESULTS_FILE
    records = load_results(results_path)
    done = {record_key(r) for r in records}
    todo = [spec for spec in specs if spec.key not in done]
    log.info("%s: %d episodes done, %d to run", out, len(specs) - len(todo), len(todo))
    started = time.perf_counter()
    disable = not settings.progress or not sys.stderr.isatty()
    episodes = map_unordered(
        run_episode, todo, settings.backend, settings.workers, settings.address
    )
    with tqdm(total=len(todo), unit="episode", disable=disable) as bar:
        try:
            for record in episodes:
                append_record(results_path, record)
                records.append(record)
                if record["error"] is not None:
                    log.warning(
                        "%s %s %d robots seed %d failed: %s: %s",
                        *record_key(record),
                        record["error"]["type"],
                        record["error"]["message"],
                    )
                bar.update()
        finally:
            # Stops the workers now, also when this loop is interrupted.
            getattr(episodes, "close", lambda: None)()
    write_sorted(results_path, records)
    leaderboard.write_all(
        out,
        records,
        config,
        run={
            "command": command,
            "episodes_run": len(todo),
            "run_wall_s": time.perf_counter() - started,
            "workers": settings.workers,
            "backend": settings.backend,
            "address": settings.address,
            "provenance": source,
        },
    )
    return out


# ---- command line ---------------------------------------------------------------------


def _field_help(name: str) -> str:
    """The help text of ``Settings.name`` (its field metadata)."""
    return str(next(f for f in fields(Settings) if f.name == name).metadata.get("help", ""))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser; every option's help is the docstring of its field."""
    parser = argparse.ArgumentParser(
        prog="mrlsp-bench", description=__doc__.split("\n")[0], allow_abbrev=False
    )
    h = _field_help
    parser.add_argument("--worlds", nargs="+", default=list(Settings.worlds), help=h("worlds"))
    parser.add_argument("--planners", nargs="+", default=[], help=h("planners"))
    parser.add_argument(
        "--robots", nargs="+", type=int, default=list(Settings.robots), help=h("robots")
    )
    parser.add_argument("--seeds", default=None, help=h("seeds"))
    add_only_argument(parser)
    add_backend_arguments(parser, workers=Settings.workers)
    parser.add_argument("--out", type=Path, default=None, help=h("out"))
    parser.add_argument("--max-cycles", type=int, default=None, help=h("max_cycles"))
    parser.add_argument("--small", action="store_true", help=h("small"))
    parser.add_argument("--quick", action="store_true", help=h("quick"))
    parser.add_argument(
        "--video", nargs=4, metavar=("WORLD", "PLANNER", "ROBOTS", "SEED"), help=h("video")
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="hide the progress bar (shown on terminals)"
    )
    parser.add_argument("--allow-dirty", action="store_true", help=h("allow_dirty"))
    return parser


def add_only_argument(parser: argparse.ArgumentParser, default: Any = None) -> None:
    """``--only PLANNER WORLD ROBOTS`` (repeatable), read into a list of triples."""
    parser.add_argument(
        "--only",
        nargs=3,
        action="append",
        default=default,
        metavar=("PLANNER", "WORLD", "ROBOTS"),
        help=_field_help("only"),
    )


def only_triples(
    parser: argparse.ArgumentParser, only: Sequence[Sequence[str]] | None
) -> tuple[tuple[str, str, int], ...]:
    """The ``--only`` arguments with ROBOTS as integers (a usage error if not)."""
    triples = []
    for planner, world, robots in only or ():
        try:
            triples.append((planner, world, int(robots)))
        except ValueError:
            parser.error(f"--only ROBOTS must be an integer, got {robots!r}")
    return tuple(triples)


def settings_from_args(args: argparse.Namespace, **overrides: Any) -> Settings:
    """:class:`Settings` from parsed arguments: every field the namespace has, by name.

    Lists become tuples, ``--no-progress`` sets ``progress``; ``overrides`` (the fields a
    command works out itself, such as ``seeds`` or ``only``) win.
    """
    values: dict[str, Any] = {}
    for f in fields(Settings):
        if hasattr(args, f.name):
            value = getattr(args, f.name)
            values[f.name] = tuple(value) if isinstance(value, list) else value
    if hasattr(args, "no_progress"):
        values["progress"] = not args.no_progress
    return Settings(**{**values, **overrides})


def parse_settings(argv: Sequence[str] | None = None) -> Settings:
    """Parse the command line into :class:`Settings` (exits with a usage error if bad)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    video = None
    if args.video is not None:
        world, planner, robots, seed = args.video
        try:
            video = (world, planner, int(robots), int(seed))
        except ValueError:
            parser.error(f"--video ROBOTS and SEED must be integers, got {robots!r} {seed!r}")
    seeds = args.seeds or (QUICK_SEEDS if args.quick else TEST_SEEDS)
    try:
        parse_seeds(seeds)
    except ValueError as err:
        parser.error(f"--seeds: {err}")
    return settings_from_args(args, seeds=seeds, only=only_triples(parser, args.only), video=video)


def paper_cells(
    planners: Mapping[str, PlannerFactory] | None = None,
) -> tuple[tuple[str, str, int], ...]:
    """The cells of :data:`PAPER_ONLY` whose planner exists (registered by default)."""
    known = registered_planners() if planners is None else planners
    return tuple(cell for cell in PAPER_ONLY if cell[0] in known)


def quick_defaults(
    settings: Settings, planners: Mapping[str, PlannerFactory] | None = None
) -> Settings:
    """``settings`` with ``--quick``'s default cells.

    That is :func:`paper_cells` unless ``--only`` was given; other settings are returned
    unchanged.
    """
    if not settings.quick or settings.only:
        return settings
    return dataclasses.replace(settings, only=paper_cells(planners))


def run_video(settings: Settings, planners: Mapping[str, PlannerFactory] | None = None) -> Path:
    """Record the episode named by ``settings.video`` to ``OUT/videos/``.

    Into ``benchmarks/results/`` only as :func:`run_benchmark` writes there (a clean git
    tree, or ``settings.allow_dirty``).
    """
    if settings.video is None:
        raise ValueError("settings.video is not set")
    world, planner, robots, seed = settings.video
    planners = registered_planners() if planners is None else planners
    single = dataclasses.replace(
        settings, worlds=(world,), planners=(planner,), robots=(robots,), seeds=str(seed)
    )
    (spec,) = episode_specs(single, planners)
    provenance.check_clean(settings.out_dir, settings.allow_dirty)
    path = settings.out_dir / "videos" / f"{world}_{planner}_{robots}robots_{seed}.mp4"
    summary = record_video(spec, path)
    log.info("wrote %s (%d frames)", path, summary["frames"])
    return path


def main(
    argv: Sequence[str] | None = None, planners: Mapping[str, PlannerFactory] | None = None
) -> int:
    """Command-line entry point; returns the exit code (130 after Ctrl-C).

    Args:
        argv: The arguments (``sys.argv[1:]`` by default).
        planners: Name -> planner factory; ``agents.registry.PLANNERS`` by default.
    """
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    settings = quick_defaults(parse_settings(argv), planners)
    command = "python -m benchmarks.run" + "".join(
        f" {a}" for a in (sys.argv[1:] if argv is None else argv)
    )
    try:
        if settings.video is not None:
            run_video(settings, planners)
        else:
            started = time.monotonic()
            out = run_benchmark(settings, planners, command=command)
            sys.stdout.write(summary_text(out, time.monotonic() - started))
    except (ValueError, RuntimeError) as err:
        build_parser().exit(2, f"mrlsp-bench: error: {err}\n")
    except KeyboardInterrupt:
        sys.stderr.write(interrupted_message(settings.out_dir))
        return 130
    return 0


def summary_text(out: Path, wall_s: float) -> str:
    """What the command prints after a run: the compact table and where the rest is."""
    config = json.loads((out / CONFIG_FILE).read_text(encoding="utf-8"))
    table = report.terminal_table(load_results(out / RESULTS_FILE), config)
    return (
        f"{table}\n\nThis command: {wall_s:.0f} s. Full tables, paired tests and plots:"
        f" {out / 'LEADERBOARD.md'}\n"
    )


def interrupted_message(out: Path) -> str:
    """What to tell the user after Ctrl-C: what is kept and how to resume."""
    done = len(load_results(out / RESULTS_FILE))
    return (
        f"interrupted: {done} finished episodes are in {out / RESULTS_FILE}; "
        "run the same command again to resume\n"
    )


if __name__ == "__main__":
    # Run the importable module's main, not this __main__ copy: Ray pickles functions
    # and classes of __main__ by value (with their module's globals), which fails.
    from benchmarks.run import main as _main

    raise SystemExit(_main())
