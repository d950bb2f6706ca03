"""Golden record: what the worlds, the envs and the planners do for fixed seeds.

``python -m tests.golden`` prints whether the committed record still holds;
``python -m tests.golden --update [PART ...]`` rewrites it deliberately. A change to a
world generator, the simulator, the camera or a planner's decisions shows up here as a
difference, where every same-process determinism test would pass. Record why in the env
card's version history (``mrlsp_env/envs/card.py``) when you regenerate it.

Parts (each a JSON file under ``tests/golden/``):

- ``worlds``: :meth:`mrlsp_env.maps.World.fingerprint` for seeds of the training,
  validation and test ranges, both kinds, full-size and small.
- ``transcripts``: a SHA-256 of 50 seeded random-action steps (every observation array,
  including the panoramas, rewards, terminations, truncations and infos) per env
  configuration: both worlds, camera on and off, 1-3 robots.
- ``panoramas``: a SHA-256 of the camera's bytes at fixed poses (the start, the goal and
  four free cells drawn with a fixed seed) of one map per world, at the env's default
  camera size.
- ``decisions``: every registered planner's actions over a short seeded episode (small
  worlds, 1 and 3 robots): the number of steps and a SHA-256 of the action sequence.
- ``episodes``: the records of a small leaderboard slice (every registered planner, small
  worlds, 1-3 robots, four test seeds) with their timing fields removed and floats rounded
  to 9 significant digits.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
PARTS: tuple[str, ...] = ("worlds", "transcripts", "panoramas", "decisions", "episodes")
WORLD_SEEDS: tuple[int, ...] = (1000, 1001, 1499, 1500, 1599, 2000, 2050, 2099)
TRANSCRIPT_STEPS = 50
#: Small-world seeds where the optimistic planner explores (8-46 steps), so the learned
#: planners make real decisions (on most small seeds the goal is in view at once).
EPISODE_SEEDS = "2008,2013,2015,2018"
REGENERATE = (
    "if the change is deliberate, regenerate it with `python -m tests.golden --update {part}` "
    "and say why in the env card's version history (mrlsp_env/envs/card.py)"
)


def world_fingerprints() -> dict[str, str]:
    """``{"KIND/SIZE/SEED": fingerprint}`` for :data:`WORLD_SEEDS`."""
    from mrlsp_env import maps

    out = {}
    for kind in ("office", "maze"):
        for size, config in (("full", None), ("small", maps.small_config(kind))):
            for seed in WORLD_SEEDS:
                out[f"{kind}/{size}/{seed}"] = maps.generate(kind, seed, config).fingerprint()
    return out


def _hash_value(h: Any, value: Any) -> None:
    if isinstance(value, np.ndarray):
        h.update(f"{value.dtype}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, Mapping):
        for key in sorted(value):
            h.update(repr(key).encode())
            _hash_value(h, value[key])
    elif isinstance(value, (list, tuple)):
        h.update(f"seq{len(value)}".encode())
        for item in value:
            _hash_value(h, item)
    else:
        h.update(repr(value).encode())


def transcript(world: str, robots: int, camera: bool, steps: int = TRANSCRIPT_STEPS) -> str:
    """SHA-256 of ``steps`` seeded random-action steps of one env configuration."""
    import mrlsp_env

    env = {"office": mrlsp_env.office_v0, "maze": mrlsp_env.maze_v0}[world].parallel_env(
        num_robots=robots, camera=camera, camera_threads=1
    )
    h = hashlib.sha256()
    observations, infos = env.reset(seed=2000 + robots)
    _hash_value(h, (observations, infos))
    rng = np.random.default_rng(7)
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        _hash_value(h, env.step(actions))
    env.close()
    return h.hexdigest()


def transcripts() -> dict[str, str]:
    """``{"WORLD/ROBOTS/camera|nocamera": hash}`` for every env configuration."""
    return {
        f"{world}/{robots}/{'camera' if camera else 'nocamera'}": transcript(world, robots, camera)
        for world in ("office", "maze")
        for robots in (1, 2, 3)
        for camera in (False, True)
    }


def panoramas() -> dict[str, str]:
    """``{"WORLD/SEED/POSE": hash}`` of panoramas at fixed poses (default camera size)."""
    from mrlsp_env import maps, sensing

    out = {}
    for world in ("office", "maze"):
        for seed in (2000, 1500):
            w = maps.generate(world, seed)
            camera = sensing.Camera(resolution_m=w.resolution_m, threads=1)
            free = np.argwhere(w.occupancy == 0)
            picks = free[np.random.default_rng(seed).choice(len(free), 4, replace=False)]
            poses = {
                "start": (w.start.y / w.resolution_m, w.start.x / w.resolution_m),
                "goal": (w.goal.y / w.resolution_m, w.goal.x / w.resolution_m),
                **{f"free{k}": (float(r), float(c)) for k, (r, c) in enumerate(picks)},
            }
            images = camera.render(w.semantic, list(poses.values()))
            for name, image in zip(poses, images, strict=True):
                key = f"{world}/{seed}/{name}"
                out[key] = hashlib.sha256(np.ascontiguousarray(image).tobytes()).hexdigest()
    return out


#: Small-world seeds where every planner has choices to make (the goal is not in view).
DECISION_SEEDS = {"office": 2015, "maze": 2008}
DECISION_STEPS = 40


def decisions() -> dict[str, Any]:
    """``{"WORLD/PLANNER/ROBOTS": {"steps", "actions_sha256"}}`` of short seeded episodes."""
    from benchmarks import run as bench
    from benchmarks.episode import EpisodeSpec, _reset_planner, make_env, make_planner

    out: dict[str, Any] = {}
    for name in sorted(bench.registered_planners()):
        for world in ("office", "maze"):
            for robots in (1, 3):
                spec = EpisodeSpec(world, name, robots, DECISION_SEEDS[world], small=True)
                planner = make_planner(spec)
                env = make_env(spec, camera=bool(planner.needs_camera))
                observations, _ = env.reset(seed=spec.seed)
                _reset_planner(planner, env, spec.seed)
                h = hashlib.sha256()
                steps = 0
                while env.agents and steps < DECISION_STEPS:
                    actions = planner.act(observations)
                    h.update(repr(sorted(actions.items())).encode())
                    observations, *_ = env.step(actions)
                    steps += 1
                env.close()
                out[f"{world}/{name}/{robots}"] = {"steps": steps, "actions_sha256": h.hexdigest()}
    return out


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return float(f"{value:.9g}")
    if isinstance(value, Mapping):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


def untimed(record: Mapping[str, Any]) -> dict[str, Any]:
    """A runner record without the fields that measure time."""
    from benchmarks.records import TIMING_FIELDS

    out = {k: v for k, v in record.items() if k not in TIMING_FIELDS}
    if out.get("planner_stats"):
        out["planner_stats"] = {
            k: v for k, v in out["planner_stats"].items() if not k.endswith(("_ms_per_step", "_s"))
        }
    return _rounded(out)


def episodes(workers: int = 2) -> dict[str, Any]:
    """``{"WORLD/PLANNER/ROBOTS/SEED": untimed record}`` of the leaderboard slice."""
    from benchmarks import run as bench
    from mrlsp_env.backends import map_unordered

    settings = bench.Settings(small=True, seeds=EPISODE_SEEDS, workers=workers, progress=False)
    specs = bench.episode_specs(settings, bench.registered_planners())
    records = map_unordered(bench.run_episode, specs, workers=workers)
    out = {"/".join(map(str, bench.record_key(r))): untimed(r) for r in records}
    return dict(sorted(out.items()))


COMPUTE = {
    "worlds": world_fingerprints,
    "transcripts": transcripts,
    "panoramas": panoramas,
    "decisions": decisions,
    "episodes": episodes,
}


def path(part: str) -> Path:
    """File of one part of the record."""
    return GOLDEN_DIR / f"{part}.json"


def load(part: str) -> dict[str, Any]:
    """The committed record of ``part``."""
    return json.loads(path(part).read_text(encoding="utf-8"))


def differences(part: str, now: Mapping[str, Any]) -> list[str]:
    """Keys whose value differs from the committed record (missing or extra keys too)."""
    stored = load(part)
    keys = sorted(set(stored) | set(now))
    return [k for k in keys if stored.get(k) != now.get(k)]


def message(part: str, diff: Sequence[str]) -> str:
    """What a failing golden check says."""
    shown = ", ".join(diff[:8]) + (f" and {len(diff) - 8} more" if len(diff) > 8 else "")
    return (
        f"the golden {part} record changed for {len(diff)} entries ({shown}); "
        + REGENERATE.format(part=part)
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Check (default) or rewrite (``--update``) the golden record."""
    from mrlsp_env.io import atomic_write_text

    parser = argparse.ArgumentParser(prog="python -m tests.golden", description=__doc__)
    parser.add_argument("parts", nargs="*", metavar="PART", help=f"any of {', '.join(PARTS)}")
    parser.add_argument("--update", action="store_true", help="rewrite the record")
    args = parser.parse_args(argv)
    unknown = [p for p in args.parts if p not in PARTS]
    if unknown:
        parser.error(f"unknown parts {unknown}; the parts are {', '.join(PARTS)}")
    failed = False
    for part in args.parts or PARTS:
        now = COMPUTE[part]()
        if args.update:
            GOLDEN_DIR.mkdir(exist_ok=True)
            text = json.dumps(now, indent=1, sort_keys=True) + "\n"
            atomic_write_text(path(part), text)
            print(f"wrote {path(part)} ({len(now)} entries)")
            continue
        diff = differences(part, now)
        print(f"{part}: {'holds' if not diff else message(part, diff)}")
        failed |= bool(diff)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
