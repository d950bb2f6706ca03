r"""The whole leaderboard in one command: every planner, both worlds, 1-3 robots, 100 test maps.

Run::

    python -m benchmarks.full                      # about an hour or more on two cores
    python -m benchmarks.full --backend ray --address auto   # on a Ray cluster

It runs every registered planner (``agents.registry.PLANNERS``) on ``office`` and
``maze`` with 1, 2 and 3 robots on seeds 2000-2099 (except ``mrlsp_100k``, MR-LSP with
100,000 samples, which plays only the office with 3 robots, as in the paper; ``--only``
sets other limits, ``--every-cell`` none) into one folder (default
``benchmarks/results/leaderboard``) with :func:`benchmarks.run.run_benchmark`, then
records a video gallery: one episode per world x planner x team size on one fixed seed
(``--video-seed``, default the first seed), as ``OUT/videos/WORLD_PLANNER_Nrobots_SEED.mp4``
with a poster PNG of its last frame beside it, listed in ``OUT/GALLERY.md``. It adds the
total wall time to ``OUT/run_info.json`` and ``OUT/TIMING.md``, and writes the summary
page: the leaderboard tables with the command, commit, machine, wall time and gallery,
to ``benchmarks/results/LEADERBOARD.md`` (or ``OUT/SUMMARY.md`` when ``--out`` is not
the default folder, so a trial run never overwrites the committed page; ``--summary``
chooses another path).

Everything resumes: an interrupted run (Ctrl-C, a killed process) started again runs
only the missing episodes and videos. Workers (local processes or Ray tasks) send the
videos' bytes back; only this process writes files. ``--small`` plays the small
test-size worlds (for trying it out in a minute).

Into ``benchmarks/results/`` (the default) it writes only from a git tree without
uncommitted changes to tracked files, unless ``--allow-dirty`` is given; ``run_info.json``
records the commit and, for a dirty tree, a SHA-256 of ``git diff HEAD``
(:mod:`benchmarks.provenance`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from benchmarks import RESULTS_DIR, plots, provenance, report, stats
from benchmarks import run as bench
from benchmarks.episode import EpisodeSpec, PlannerFactory, record_video
from benchmarks.records import CONFIG_FILE, RESULTS_FILE, load_results
from mrlsp_env.backends import add_backend_arguments, map_unordered
from mrlsp_env.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from mrlsp_env.seeds import parse_seeds

log = logging.getLogger("benchmarks.full")

SUMMARY = RESULTS_DIR / "LEADERBOARD.md"
VIDEOS = "videos"
GALLERY = "GALLERY.md"

VideoJob = tuple[EpisodeSpec, str]


def video_name(spec: EpisodeSpec) -> str:
    """File stem of an episode's video and poster: ``WORLD_PLANNER_Nrobots_SEED``."""
    return f"{spec.world}_{spec.planner}_{spec.robots}robots_{spec.seed}"


def record_video_bytes(job: VideoJob) -> tuple[str, bytes, bytes, dict[str, Any]]:
    """Record one video in a scratch folder; return its name, mp4 and poster bytes, summary.

    Runs in a worker (possibly on another machine), so it writes nothing that stays.
    """
    spec, name = job
    with tempfile.TemporaryDirectory() as tmp:
        video, poster = Path(tmp) / f"{name}.mp4", Path(tmp) / f"{name}.png"
        summary = record_video(spec, video, poster=poster)
        last = next(iter((summary.get("infos") or {}).values()), {})
        info = {
            "frames": int(summary["frames"]),
            "steps": int(summary["steps"]),
            "success": bool(last.get("success", False)),
        }
        return name, video.read_bytes(), poster.read_bytes(), info


def video_jobs(
    settings: bench.Settings, planners: Mapping[str, PlannerFactory], seed: int
) -> list[VideoJob]:
    """One job per world x planner x team size of ``settings``, on ``seed``."""
    single = dataclasses.replace(settings, seeds=str(seed))
    return [(spec, video_name(spec)) for spec in bench.episode_specs(single, planners)]


def gallery_markdown(jobs: Sequence[VideoJob], link_prefix: str = "") -> str:
    """The gallery: per world, a planner x team size table of posters linking the videos."""
    worlds = sorted({spec.world for spec, _ in jobs})
    lines = []
    for world in worlds:
        mine = [(spec, name) for spec, name in jobs if spec.world == world]
        robots = sorted({spec.robots for spec, _ in mine})
        planners = sorted({spec.planner for spec, _ in mine})
        seeds = sorted({spec.seed for spec, _ in mine})
        names = {(spec.planner, spec.robots): name for spec, name in mine}
        lines += ["", f"### {world} (seed {', '.join(map(str, seeds))})", ""]
        rows = []
        for planner in planners:
            cells = []
            for n in robots:
                name = names.get((planner, n))
                if name is None:
                    cells.append(report.MISSING)
                    continue
                link = f"{link_prefix}{VIDEOS}/{name}"
                cells.append(f"[![{name}]({link}.png)]({link}.mp4)")
            rows.append([planner, *cells])
        lines += report.md_table(["planner", *(report.robots_label(n) for n in robots)], rows)
    return "\n".join(lines) + "\n"


def record_gallery(
    settings: bench.Settings, planners: Mapping[str, PlannerFactory], seed: int
) -> tuple[list[VideoJob], int]:
    """Record the videos that are missing; write ``GALLERY.md``. Returns jobs, videos made."""
    out = settings.out_dir
    folder = out / VIDEOS
    jobs = video_jobs(settings, planners, seed)
    todo = [
        job
        for job in jobs
        if not ((folder / f"{job[1]}.mp4").exists() and (folder / f"{job[1]}.png").exists())
    ]
    log.info("%s: %d videos done, %d to record", folder, len(jobs) - len(todo), len(todo))
    made = 0
    results = map_unordered(
        record_video_bytes, todo, settings.backend, settings.workers, settings.address
    )
    try:
        for name, video, poster, info in results:
            # The poster last: a video without its poster is recorded again on resume.
            atomic_write_bytes(folder / f"{name}.mp4", video)
            atomic_write_bytes(folder / f"{name}.png", poster)
            log.info("wrote %s.mp4 (%d frames, success %s)", name, info["frames"], info["success"])
            made += 1
    finally:
        getattr(results, "close", lambda: None)()
    page = "# Video gallery\n\nOne episode per world x planner x team size.\n"
    atomic_write_text(out / GALLERY, page + gallery_markdown(jobs))
    return jobs, made


def summary_markdown(
    out: Path,
    summary_path: Path,
    info: Mapping[str, Any],
    jobs: Sequence[VideoJob],
) -> str:
    """The summary page: run facts, the leaderboard tables and the gallery."""
    records = load_results(out / RESULTS_FILE)
    config = json.loads((out / CONFIG_FILE).read_text(encoding="utf-8"))
    prefix = os.path.relpath(out, summary_path.parent).replace(os.sep, "/") + "/"
    board = stats.tables(records, config)
    scatters, team_plots = plots.plot_names(board.cells)
    body = report.markdown(
        board,
        config,
        [name for *_, name in scatters],
        team_plots,
        link_prefix=prefix,
    )
    full = info["full"]
    head = [
        "# Leaderboard: every planner, both worlds, 1-3 robots",
        "",
        f"Command: `{full['command']}`  ",
        f"Commit: `{info['commit']}`, date {info['date']}  ",
        f"Machine: {info['machine']}  ",
        f"Wall time: {full['wall_s']:.0f} s ({full['episodes_wall_s']:.0f} s episodes,"
        f" {full['videos_wall_s']:.0f} s videos) with {full['workers']} workers,"
        f" backend {full['backend']} (this invocation; a resumed run counts only itself).",
        "",
        f"Results folder: [{prefix}]({prefix}) (`results.jsonl`, `config.json`,"
        f" [TIMING.md]({prefix}TIMING.md), [GALLERY.md]({prefix}{GALLERY})).",
        "",
    ]
    # The folder's page without its own title line.
    tables = body.split("\n", 1)[1]
    gallery = ["", "## Video gallery", gallery_markdown(jobs, prefix)] if jobs else []
    return "\n".join(head) + tables + "\n".join(gallery)


def run_full(
    settings: bench.Settings,
    video_seed: int | None = None,
    videos: bool = True,
    summary: Path | None = None,
    planners: Mapping[str, PlannerFactory] | None = None,
    command: str | None = None,
) -> Path:
    """Run (or resume) the whole leaderboard, its gallery and its summary page.

    Args:
        settings: The runner settings (every planner, world, team size and seed).
        video_seed: Seed of the gallery's episodes (default: the first seed).
        videos: Record the gallery.
        summary: Path of the summary page (see the module docstring for the default).
        planners: Name -> planner factory; ``agents.registry.PLANNERS`` by default.
        command: The command line, for the run information.

    Returns:
        The path of the summary page.
    """
    started = time.perf_counter()
    if summary is not None:  # a page outside the results folder: its own check
        provenance.check_clean(Path(summary).parent, settings.allow_dirty)
    planners = bench.registered_planners() if planners is None else planners
    out = bench.run_benchmark(settings, planners, command=command)
    episodes_s = time.perf_counter() - started
    seed = parse_seeds(settings.seeds)[0] if video_seed is None else int(video_seed)
    jobs: list[VideoJob] = []
    made = 0
    if videos:
        jobs, made = record_gallery(settings, planners, seed)
    wall_s = time.perf_counter() - started
    info = json.loads((out / "run_info.json").read_text(encoding="utf-8"))
    info["full"] = {
        "command": command,
        "wall_s": wall_s,
        "episodes_wall_s": episodes_s,
        "videos_wall_s": wall_s - episodes_s,
        "videos": made,
        "video_seed": seed if videos else None,
        "workers": settings.workers,
        "backend": settings.backend,
    }
    atomic_write_json(out / "run_info.json", info)
    atomic_write_text(out / "TIMING.md", report.timing_markdown(info))
    if summary is None:
        default = Path(settings.out_dir).resolve() == bench.DEFAULT_OUT.resolve()
        summary = SUMMARY if default else out / "SUMMARY.md"
    atomic_write_text(summary, summary_markdown(out, Path(summary), info, jobs))
    return Path(summary)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.full", description=__doc__.split("\n")[0], allow_abbrev=False
    )
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    parser.add_argument("--planners", nargs="+", default=[], help="default: every registered")
    parser.add_argument("--worlds", nargs="+", default=["office", "maze"])
    parser.add_argument("--robots", nargs="+", type=int, default=[1, 2, 3])
    parser.add_argument("--seeds", default=bench.TEST_SEEDS, help="test seeds (2000-2099)")
    bench.add_only_argument(parser)
    parser.add_argument(
        "--every-cell",
        action="store_true",
        help="play every planner in every cell (default: mrlsp_100k only in office, 3 robots)",
    )
    add_backend_arguments(parser)
    parser.add_argument("--small", action="store_true", help="small test-size worlds")
    parser.add_argument("--max-cycles", type=int, default=None, help="step limit per episode")
    parser.add_argument("--video-seed", type=int, default=None, help="seed of the gallery")
    parser.add_argument("--no-videos", action="store_true", help="skip the video gallery")
    parser.add_argument("--summary", type=Path, default=None, help="path of the summary page")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    provenance.add_allow_dirty_argument(parser)
    return parser


def main(
    argv: Sequence[str] | None = None, planners: Mapping[str, PlannerFactory] | None = None
) -> int:
    """Command-line entry point; returns the exit code (130 after Ctrl-C)."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    parser = build_parser()
    args = parser.parse_args(argv)
    command = "python -m benchmarks.full" + "".join(
        f" {a}" for a in (sys.argv[1:] if argv is None else argv)
    )
    if args.only:
        only = bench.only_triples(parser, args.only)
    elif args.every_cell:
        only = ()
    else:
        only = bench.paper_cells(planners)
    settings = bench.settings_from_args(args, only=only)
    try:
        summary = run_full(
            settings, args.video_seed, not args.no_videos, args.summary, planners, command
        )
    except (ValueError, RuntimeError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    except KeyboardInterrupt:
        sys.stderr.write(bench.interrupted_message(settings.out_dir))
        return 130
    log.info("wrote %s", summary)
    return 0


if __name__ == "__main__":
    # Run the importable module's main, not this __main__ copy: Ray pickles functions
    # and classes of __main__ by value (with their module's globals), which fails.
    from benchmarks.full import main as _main

    raise SystemExit(_main())
