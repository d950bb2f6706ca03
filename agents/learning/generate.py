"""Training data of the subgoal-property network: ``python -m agents.learning.generate``.

DESIGN.md section 7 (ref): the optimistic planner drives a robot through training maps
(``--driver`` picks another planner: a learned one gives DAgger-style data from the states
that planner reaches itself);
at every step, every *new* frontier (a cell set the frontier tracker has not seen
before) that the planners would consider (reachable by a robot, goal reachable through
unknown space) becomes one sample: the panorama of the closest robot rolled to the
subgoal (:func:`agents.learning.features.subgoal_inputs`), the subgoal and goal positions
in that view's frame, and the labels of :func:`agents.learning.labels.subgoal_labels`.
The frontiers are DESIGN.md's of the raw known map, or with ``--inflated-frontiers`` those
the registered planners plan over by default (:mod:`agents.frontier_agent`), so that the
network learns from the frontiers it is asked about.

Output folder: one compressed shard ``shard_<seed>.npz`` per map (written atomically, so
an interrupted run resumes where it stopped: finished shards are kept) and
``manifest.json`` with the settings, the seeds and per-map counts. A folder made with
other settings is refused. Test maps (seeds 2000-2099) are refused.

Maps run in local worker processes, or as Ray tasks with ``--backend ray`` (``--address
auto`` for a cluster; :mod:`mrlsp_env.backends`, ``docs/ray_cluster.md``); the workers
send their samples back and only this process writes the shards.

Example:
    python -m agents.learning.generate --world office --seeds 1000-1499 --out data/office
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.learning.features import (
    IMAGE_SHAPE,
    MAP_CONTEXT_SCALES,
    MAP_CONTEXT_SIZE,
    subgoal_inputs,
)
from agents.learning.features import map_context as map_crops
from agents.learning.labels import LABEL_FIELDS, subgoal_labels
from agents.learning.shards import (
    MANIFEST_FILE,
    MAP_FIELD,
    SAMPLE_FIELDS,
    check_world_version,
    load_shards,
    read_shard,
    sample_fields,
    shard_path,
    write_shard,
)
from mrlsp_env.checks import check_int
from mrlsp_env.progress import progress_bar

__all__ = [
    "DRIVERS",
    "MAP_FIELD",
    "SAMPLE_FIELDS",
    "GenerateSettings",
    "generate",
    "generate_map",
    "load_shards",
    "main",
    "sample_fields",
]

_log = logging.getLogger(__name__)

FORMAT_VERSION = 1
#: Planners that may drive the robots (registry names).
DRIVERS: tuple[str, ...] = ("optimistic", "lsa_lsp", "mrlsp")
#: The drivers that plan with a subgoal network.
LEARNED_DRIVERS: tuple[str, ...] = ("lsa_lsp", "mrlsp")


@dataclass(frozen=True)
class GenerateSettings:
    """Settings of one data set (everything that changes its samples).

    Attributes:
        world: ``"office"`` or ``"maze"``.
        small: Use the small test-size worlds.
        num_robots: Team size of the planner that drives.
        max_cycles: Step limit per map.
        driver: Registry name of the planner that drives (one of :data:`DRIVERS`).
        driver_weights: With a learned driver, the weights it plans with: ``None`` for
            the world's shipped weights, or a checkpoint path. The manifest records the
            weights' digest, so data of other weights is never mixed into one folder.
        image_shape: ``(height, width)`` of the stored images.
        camera_shape: ``(height, width)`` of the rendered panorama.
        map_context: Also store the team map around each subgoal
            (:func:`agents.learning.features.map_context`, :data:`MAP_FIELD`), the input
            of a network with ``NetConfig.map_channels`` (not in the paper).
        inflated_frontiers: Sample the frontiers the registered planners plan over by
            default (the reference planners' frontiers of the known map with obstacles
            grown by the driver's inflation radius, not grouped;
            :mod:`agents.frontier_agent`), and let the driver plan over them too. As
            those planners do, once no such frontier is left to explore, the samples and
            the driver take DESIGN.md's frontiers of the raw map for the rest of the
            map. ``False`` (default): DESIGN.md's frontiers throughout.
    """

    world: str = "office"
    small: bool = False
    num_robots: int = 1
    max_cycles: int = 1000
    image_shape: tuple[int, int] = IMAGE_SHAPE
    camera_shape: tuple[int, int] = (128, 512)
    driver: str = "optimistic"
    driver_weights: str | None = None
    map_context: bool = False
    inflated_frontiers: bool = False

    def __post_init__(self) -> None:
        """Check the fields."""
        if self.world not in ("office", "maze"):
            raise ValueError(f"world must be 'office' or 'maze', got {self.world!r}")
        for name in ("num_robots", "max_cycles"):
            check_int(name, getattr(self, name), 1)
        for name in ("image_shape", "camera_shape"):
            shape = tuple(getattr(self, name))
            if len(shape) != 2 or any(int(v) < 1 for v in shape):
                raise ValueError(f"{name} must be (height, width) > 0, got {shape}")
            object.__setattr__(self, name, tuple(int(v) for v in shape))
        for name in ("small", "map_context", "inflated_frontiers"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.driver not in DRIVERS:
            raise ValueError(f"driver must be one of {list(DRIVERS)}, got {self.driver!r}")
        if self.driver_weights is not None and self.driver not in LEARNED_DRIVERS:
            raise ValueError(
                f"driver_weights is for the learned drivers {list(LEARNED_DRIVERS)}; "
                f"the {self.driver!r} driver takes none"
            )

    def to_json(self) -> dict[str, Any]:
        """The settings as stored in the manifest."""
        from mrlsp_env.maps import generator_version

        fields = json.loads(json.dumps(asdict(self)))
        # The default driver adds nothing, so manifests written before drivers existed
        # still match their settings.
        del fields["driver"], fields["driver_weights"], fields["map_context"]
        del fields["inflated_frontiers"]
        if self.driver != "optimistic":
            fields["driver"] = self.driver
            fields["driver_weights_sha256"] = self.driver_digest()
        if self.map_context:
            fields["map_context"] = {"size": MAP_CONTEXT_SIZE, "scales": list(MAP_CONTEXT_SCALES)}
        if self.inflated_frontiers:
            fields["frontiers"] = "inflated, not grouped"
        return {"format": FORMAT_VERSION, "world_version": generator_version(self.world), **fields}

    def driver_digest(self) -> str | None:
        """SHA-256 of the learned driver's weights; ``None`` for a driver without any."""
        if self.driver not in LEARNED_DRIVERS:
            return None
        from agents.learning.checkpoint import load_checkpoint
        from agents.learning.estimator import shipped_weights

        path = self.driver_weights or shipped_weights(self.world)
        return str(load_checkpoint(path)[1]["sha256"])

    def make_driver(self) -> Any:
        """A fresh instance of the driving planner."""
        from agents.registry import make_agent

        # The driver plans over the frontiers that are sampled (the tracker of
        # generate_map), whatever the planners' default.
        inflated = self.inflated_frontiers
        if self.driver in LEARNED_DRIVERS:
            return make_agent(
                self.driver, weights=self.driver_weights or self.world, inflated_frontiers=inflated
            )
        return make_agent(self.driver, inflated_frontiers=inflated)


def _make_env(settings: GenerateSettings) -> Any:
    from mrlsp_env import make

    height, width = settings.camera_shape
    return make(
        settings.world,
        small=settings.small,
        num_robots=settings.num_robots,
        camera=True,
        camera_height_px=height,
        camera_width_px=width,
        camera_threads=1,
        max_cycles=settings.max_cycles,
    )


def generate_map(settings: GenerateSettings, seed: int) -> dict[str, np.ndarray]:
    """Drive the settings' planner through the map of ``seed``; return its samples.

    Returns:
        ``{field: array}`` for every name of :data:`SAMPLE_FIELDS` (zero rows when no
        frontier qualified), plus ``"episode"``: ``[steps, success, cost_cells]``.
    """
    from agents.navigation import team_view
    from agents.protocol import TaskInfo
    from mrlsp_env import subgoals

    env = _make_env(settings)
    observations, _ = env.reset(seed=int(seed))
    task = TaskInfo.from_env(env)
    planner = settings.make_driver()
    planner.reset(task)
    world = env.world
    # Inflated frontiers as the planners take them: 8-connected, not grouped.
    tracker = subgoals.FrontierTracker(group_radius=0.0)
    radius = float(planner.inflation_radius_cells) if settings.inflated_frontiers else 0.0
    seen: set[int] = set()
    rows: dict[str, list[np.ndarray]] = {name: [] for name in sample_fields(settings.map_context)}
    step = 0
    infos: Mapping[str, Any] = {}
    while env.agents:
        view = team_view(observations, task)
        frontiers = tracker.update(view.known, radius)
        distances = _distances(view, frontiers) if radius > 0 else None
        if distances is not None and not distances[2].any():
            # As the planners do: no inflated frontier is left to explore, so DESIGN.md's
            # frontiers of the raw map from now on.
            radius = 0.0
            frontiers = tracker.update(view.known, radius)
            distances = None
        new = [k for k, f in enumerate(frontiers) if int(f.id) not in seen]
        seen.update(int(f.id) for f in frontiers)
        if new:
            if distances is None:
                distances = _distances(view, frontiers)
            to_frontier, to_goal, reachable = distances
            closest = np.argmin(to_frontier, axis=0)
            usable = [k for k in new if reachable[k]]
            for robot in sorted({int(closest[k]) for k in usable}):
                mine = [k for k in usable if int(closest[k]) == robot]
                labels = subgoal_labels(
                    world.occupancy,
                    view.known,
                    frontiers,
                    view.cells[robot],
                    view.goal_cell,
                    to_goal,
                )
                agent = view.agents[robot]
                points = np.array([frontiers[k].point for k in mine], dtype=np.int64)
                images, positions = subgoal_inputs(
                    observations[agent]["panorama"],
                    view.positions[robot],
                    points,
                    view.goal_cell,
                    settings.image_shape,
                )
                rows["images"].append(images)
                rows["positions"].append(positions)
                if settings.map_context:
                    rows[MAP_FIELD].append(map_crops(view.known, view.positions[robot], points))
                for name in LABEL_FIELDS:
                    rows[name].append(getattr(labels, name)[mine])
                rows["seed"].append(np.full(len(mine), int(seed), dtype=np.int32))
                rows["step"].append(np.full(len(mine), step, dtype=np.int32))
                rows["frontier_id"].append(np.array([frontiers[k].id for k in mine], np.int32))
                rows["robot_distance"].append(to_frontier[robot, mine].astype(np.float32))
                rows["goal_distance"].append(to_goal[mine].astype(np.float32))
        actions = planner.act(observations)
        observations, _, _, _, infos = env.step(actions)
        step += 1
    env.close()
    last = infos[task.agents[0]] if infos else {}
    cost = last.get("cost_m") if last.get("success") else None  # inf until known
    out = _stack(rows, settings.image_shape, sample_fields(settings.map_context))
    out["episode"] = np.array(
        [
            step,
            float(bool(last.get("success"))),
            np.nan if cost is None else cost / task.resolution_m,
        ],
        dtype=np.float64,
    )
    return out


def _distances(view: Any, frontiers: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Robot -> frontier and frontier -> goal distances, and which frontiers count.

    Returns:
        ``float64[n, m]``, ``float64[m]`` [cells] and ``bool[m]``: some robot reaches the
        frontier and the goal is reachable from it.
    """
    from mrlsp_env import subgoals

    if not frontiers:
        return np.zeros((len(view.cells), 0)), np.zeros(0), np.zeros(0, dtype=bool)
    dist = subgoals.subgoal_distances(
        view.known, view.cells, frontiers, view.goal_cell, robots_to_goal=False
    )
    to_frontier = np.asarray(dist.robot_to_frontier)
    to_goal = np.asarray(dist.frontier_to_goal)
    return to_frontier, to_goal, np.isfinite(to_goal) & np.isfinite(to_frontier).any(axis=0)


def _stack(
    rows: Mapping[str, list[np.ndarray]],
    image_shape: tuple[int, int],
    fields: Sequence[str] = SAMPLE_FIELDS,
) -> dict[str, np.ndarray]:
    channels = 2 * len(MAP_CONTEXT_SCALES)
    empty: dict[str, np.ndarray] = {
        "images": np.zeros((0, *image_shape, 3), np.uint8),
        "positions": np.zeros((0, 4), np.float32),
        MAP_FIELD: np.zeros((0, MAP_CONTEXT_SIZE, MAP_CONTEXT_SIZE, channels), np.uint8),
    }
    out = {}
    for name in fields:
        if rows[name]:
            out[name] = np.concatenate(rows[name])
        else:
            dtype = np.int32 if name in ("seed", "step", "frontier_id") else np.float32
            out[name] = empty.get(name, np.zeros(0, dtype))
    return out


def _worker(job: tuple[GenerateSettings, int]) -> tuple[int, dict[str, np.ndarray], float]:
    """One map's samples and generation time [s]; the driver writes the shard."""
    settings, seed = job
    started = time.perf_counter()
    arrays = generate_map(settings, seed)
    return seed, arrays, time.perf_counter() - started


def _check_manifest(out: Path, settings: GenerateSettings) -> dict[str, Any]:
    path = out / MANIFEST_FILE
    if not path.exists():
        return {"settings": settings.to_json(), "maps": {}}
    manifest = json.loads(path.read_text(encoding="utf-8"))
    check_world_version(path, manifest.get("settings", {}))
    if manifest.get("settings") != settings.to_json():
        raise ValueError(
            f"{out} holds data of other settings:\n"
            f"  stored {json.dumps(manifest.get('settings'))}\n"
            f"  now    {json.dumps(settings.to_json())}\nuse another --out or the same settings"
        )
    return manifest


def check_training_seeds(seeds: Sequence[int]) -> list[int]:
    """Return ``seeds`` as a list; raise ``ValueError`` if any is a test seed (2000-2099)."""
    from mrlsp_env.seeds import refuse_test_seeds

    seeds = refuse_test_seeds(seeds, "seeds", "train on other seeds (the default is 1000-1499)")
    if len(set(seeds)) != len(seeds):
        raise ValueError("seeds name a map twice; give each once")
    return seeds


def generate(
    settings: GenerateSettings,
    seeds: Sequence[int],
    out: str | os.PathLike[str],
    workers: int = 2,
    progress: bool = True,
    backend: str = "local",
    address: str | None = None,
) -> dict[str, Any]:
    """Generate (or finish generating) the data set of ``seeds`` in ``out``.

    Args:
        settings: The data settings.
        seeds: Training map seeds (test seeds 2000-2099 are refused).
        out: Output folder (created); shards already there are kept.
        workers: Worker processes (0: in this process); with ``backend="ray"``, the
            CPUs of the local Ray instance it starts (0: all).
        progress: Show a progress bar when stderr is a terminal.
        backend: ``"local"`` or ``"ray"`` (:func:`mrlsp_env.backends.map_unordered`).
        address: Ray address (``"auto"``, ``"ray://HOST:10001"``); ``None``: local.

    Returns:
        The manifest (also written to ``out/manifest.json``).

    Raises:
        ValueError: Test seeds, other settings in ``out``, or bad backend settings.
        RuntimeError: ``backend="ray"`` without Ray installed.
    """
    from mrlsp_env.backends import check_backend, map_unordered
    from mrlsp_env.io import atomic_write_json

    check_backend(backend, workers, address)
    seeds = check_training_seeds(seeds)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _check_manifest(out, settings)
    maps: dict[str, Any] = manifest["maps"]
    todo = [s for s in seeds if str(s) not in maps]
    torn = [s for s in seeds if str(s) in maps and read_shard(shard_path(out, s)) is None]
    if torn:
        _log.warning(
            "%s: the shards of %d map(s) listed in the manifest are missing or unreadable "
            "(an interrupted or damaged run), so they are generated again: seeds %s",
            out,
            len(torn),
            torn[:10],
        )
        todo = [s for s in seeds if str(s) not in maps or s in torn]
    manifest["seeds"] = sorted(set(manifest.get("seeds", [])) | set(seeds))
    jobs = [(settings, s) for s in todo]
    started = time.perf_counter()
    bar = progress_bar(len(seeds), "generate", "map", progress, initial=len(seeds) - len(todo))
    local_serial = backend == "local" and len(jobs) <= 1
    results = map_unordered(_worker, jobs, backend, 0 if local_serial else workers, address)
    try:
        for seed, arrays, wall in results:
            write_shard(shard_path(out, seed), arrays)
            episode = arrays["episode"]
            maps[str(seed)] = {
                "samples": len(arrays["prob_feasible"]),
                "wall_s": round(wall, 3),
                "steps": int(episode[0]),
                "success": bool(episode[1]),
            }
            bar.update(1)
            bar.set_postfix(samples=sum(m["samples"] for m in maps.values()))
            if len(maps) % 10 == 0:
                atomic_write_json(out / MANIFEST_FILE, _finish(manifest))
    finally:
        getattr(results, "close", lambda: None)()
        bar.close()
        manifest["last_run"] = {
            "maps": len(jobs),
            "wall_s": round(time.perf_counter() - started, 2),
            "workers": workers,
            "command": " ".join(sys.argv) if sys.argv else "",
        }
        atomic_write_json(out / MANIFEST_FILE, _finish(manifest))
    return manifest


def _finish(manifest: dict[str, Any]) -> dict[str, Any]:
    maps = manifest["maps"]
    manifest["total_samples"] = int(sum(m["samples"] for m in maps.values()))
    manifest["generation_cpu_s"] = round(sum(m["wall_s"] for m in maps.values()), 2)
    return manifest


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    from mrlsp_env.backends import add_backend_arguments
    from mrlsp_env.seeds import parse_seeds

    parser = argparse.ArgumentParser(
        prog="python -m agents.learning.generate", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--world", choices=("office", "maze"), default="office")
    parser.add_argument(
        "--seeds", default="1000-1499", help="training map seeds (default 1000-1499)"
    )
    parser.add_argument("--out", type=Path, help="output folder (default data/<world>)")
    add_backend_arguments(parser, jobs="maps")
    parser.add_argument("--small", action="store_true", help="small test-size worlds")
    parser.add_argument("--robots", type=int, default=1, help="team size of the driving planner")
    parser.add_argument(
        "--driver",
        choices=DRIVERS,
        default="optimistic",
        help="planner that drives the robots (a learned one: DAgger-style data)",
    )
    parser.add_argument(
        "--driver-weights",
        default=None,
        help="checkpoint of a learned driver (default: the world's shipped weights)",
    )
    parser.add_argument("--max-cycles", type=int, default=1000, help="step limit per map")
    parser.add_argument(
        "--map-context",
        action="store_true",
        help="also store the team map around each subgoal, the input of a network trained "
        "with --map-context (not in the paper)",
    )
    parser.add_argument(
        "--inflated-frontiers",
        action="store_true",
        help="sample (and drive over) the frontiers the planners use by default: those of "
        "the known map with obstacles grown by the inflation radius, not grouped "
        "(default: DESIGN.md's frontiers of the raw map)",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        settings = GenerateSettings(
            world=args.world,
            small=args.small,
            num_robots=args.robots,
            max_cycles=args.max_cycles,
            driver=args.driver,
            driver_weights=args.driver_weights,
            map_context=args.map_context,
            inflated_frontiers=args.inflated_frontiers,
        )
        seeds = parse_seeds(args.seeds)
        out = args.out or Path("data") / (f"{args.world}_small" if args.small else args.world)
        manifest = generate(
            settings,
            seeds,
            out,
            args.workers,
            not args.no_progress,
            backend=args.backend,
            address=args.address,
        )
    except (ValueError, RuntimeError) as err:
        parser.error(str(err))
    _log.info(
        "%d maps, %d samples in %s (%.1f s this run)",
        len(manifest["maps"]),
        manifest["total_samples"],
        out,
        manifest["last_run"]["wall_s"],
    )
    return 0


if __name__ == "__main__":
    # Run the importable module's main, not this __main__ copy: Ray pickles functions
    # and classes of __main__ by value (with their module's globals), which fails.
    from agents.learning.generate import main as _main

    raise SystemExit(_main())
