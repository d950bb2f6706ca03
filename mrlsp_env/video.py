"""Episode videos: write RGB frames to MP4 or GIF, and record one episode of an env.

Example::

    import mrlsp_env
    from mrlsp_env.video import record_episode

    summary = record_episode(mrlsp_env.office_v0, "office.mp4", seed=1000, max_steps=200)

Files are written atomically: to a temporary file in the destination's folder (with the
same suffix, which tells OpenCV the container), renamed into place when complete. A
failed write leaves the destination as it was.
"""

from __future__ import annotations

import itertools
import logging
import os
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from pettingzoo import ParallelEnv
from tqdm import tqdm

from mrlsp_env.checks import check_int, check_number

logger = logging.getLogger(__name__)

#: File suffixes that :func:`save_video` writes.
VIDEO_SUFFIXES: tuple[str, ...] = (".mp4", ".gif")

Policy = Callable[[Mapping[str, Any], ParallelEnv], Mapping[str, Any]]


def _check_frame(frame: Any, index: int, shape: tuple[int, ...] | None) -> np.ndarray:
    frame = np.asarray(frame)
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(
            f"frame {index} must be a uint8[height, width, 3] RGB image, "
            f"got {frame.dtype}{list(frame.shape)}"
        )
    if shape is not None and frame.shape != shape:
        raise ValueError(
            f"frame {index} is {frame.shape[1]} x {frame.shape[0]} px but frame 0 is "
            f"{shape[1]} x {shape[0]} px; every frame of a video must have the same size"
        )
    return frame


def _checked_frames(frames: Iterable[Any]) -> Iterator[np.ndarray]:
    shape = None
    for index, frame in enumerate(frames):
        frame = _check_frame(frame, index, shape)
        shape = frame.shape
        yield frame
    if shape is None:
        raise ValueError("frames is empty; a video needs at least one frame")


def _write_mp4(frames: Iterator[np.ndarray], path: str, fps: float) -> int:
    first = next(frames)
    height, width = first.shape[:2]
    # MPEG-4 needs even sizes and would crop the last row or column: pad it instead.
    pad_bottom, pad_right = height % 2, width % 2
    height, width = height + pad_bottom, width + pad_right
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
    if not writer.isOpened():
        raise RuntimeError(
            f"OpenCV could not open an MP4 writer ('mp4v') for {width} x {height} px at "
            f"{path}; write a .gif instead, or install an OpenCV build with FFmpeg"
        )
    count = 0
    try:
        for frame in itertools.chain([first], frames):
            bgr = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
            if pad_bottom or pad_right:
                bgr = cv2.copyMakeBorder(bgr, 0, pad_bottom, 0, pad_right, cv2.BORDER_REPLICATE)
            writer.write(bgr)
            count += 1
    finally:
        writer.release()
    return count


def _write_gif(frames: Iterator[np.ndarray], path: str, fps: float) -> int:
    from PIL import Image

    # Pillow would make each frame a palette image anyway; doing it now keeps 1 byte a pixel.
    images = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE) for f in frames]
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=max(1, round(1000.0 / fps)),
        loop=0,
    )
    return len(images)


def save_video(frames: Iterable[np.ndarray], path: str | os.PathLike[str], fps: float = 10) -> Path:
    """Write RGB frames to ``path`` as MP4 (``.mp4``, OpenCV 'mp4v') or GIF (``.gif``).

    Frames are consumed one at a time, so an MP4 of a long episode never holds the whole
    episode in memory (a GIF does: use MP4 for long episodes). MP4 frames of odd height
    or width gain one replicated row or column, as MPEG-4 needs even sizes.

    Args:
        frames: ``uint8[height, width, 3]`` RGB images, all of one size (a list or any
            iterable, e.g. a generator).
        path: Destination; the suffix picks the format. Its folder is created if missing.
        fps: Frames per second (a positive number).

    Returns:
        The destination as a :class:`~pathlib.Path`.

    Raises:
        ValueError: No frames, frames of different sizes or not RGB ``uint8``, an
            unknown suffix, or a bad ``fps``.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(
            f"cannot tell the video format of {str(path)!r}: its suffix must be one of "
            f"{list(VIDEO_SUFFIXES)}"
        )
    check_number("fps", fps, above=0, below=1e4, unit="frames per second")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        write = _write_mp4 if suffix == ".mp4" else _write_gif
        count = write(_checked_frames(frames), tmp, float(fps))
        if os.path.getsize(tmp) == 0:
            raise RuntimeError(f"the {suffix} writer produced an empty file for {path}")
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files; a video is for sharing
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    logger.info("wrote %d frames to %s", count, path)
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _random_masked_policy(seed: int) -> Policy:
    """Uniform random legal actions: from each observation's ``action_mask`` when it has one."""
    rng = np.random.default_rng(seed)

    def policy(observations: Mapping[str, Any], env: ParallelEnv) -> dict[str, Any]:
        actions = {}
        for agent in env.agents:
            obs = observations[agent]
            if isinstance(obs, Mapping) and "action_mask" in obs:
                legal = np.flatnonzero(obs["action_mask"])
                actions[agent] = int(legal[rng.integers(len(legal))])
            else:
                actions[agent] = env.action_space(agent).sample()
        return actions

    return policy


def record_episode(
    env_fn_or_env: Callable[..., ParallelEnv] | ParallelEnv,
    path: str | os.PathLike[str],
    policy: Policy | None = None,
    seed: int = 0,
    max_steps: int | None = None,
    fps: float = 10,
) -> dict[str, Any]:
    """Play one episode of a ``ParallelEnv`` and save its ``rgb_array`` frames as a video.

    Args:
        env_fn_or_env: A ``ParallelEnv`` created with ``render_mode="rgb_array"``, or a
            function that builds one from ``render_mode="rgb_array"`` (such as
            ``mrlsp_env.office_v0`` or a ``functools.partial`` of it); an env built
            here is closed at the end.
        path: Video file, ``.mp4`` or ``.gif`` (see :func:`save_video`).
        policy: ``policy(observations, env) -> {agent: action}`` for the live agents;
            by default uniform random actions among those the action masks allow,
            from a ``numpy`` generator seeded with ``seed``.
        seed: Seed of ``env.reset`` and of the default policy.
        max_steps: Stop after this many steps even if the episode goes on; ``None``
            plays until every agent is done.
        fps: Frames per second of the video.

    Returns:
        A summary: ``path``, ``frames`` (reset + one per step), ``steps``, ``seed``,
        ``episode_over`` (every agent done), ``returns`` (each agent's summed reward)
        and ``infos`` (the last ``infos`` the env returned).
    """
    if max_steps is not None:
        check_int("max_steps", max_steps, 0)
    if isinstance(env_fn_or_env, ParallelEnv):
        env, owned = env_fn_or_env, False
    elif callable(env_fn_or_env):
        env, owned = env_fn_or_env(render_mode="rgb_array"), True
    else:
        raise TypeError(
            "env_fn_or_env must be a pettingzoo ParallelEnv or a function that builds one, "
            f"got {type(env_fn_or_env).__name__}"
        )
    if getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError(
            f"record_episode needs an env with render_mode='rgb_array', got "
            f"{getattr(env, 'render_mode', None)!r}; create it with render_mode='rgb_array'"
        )
    policy = policy if policy is not None else _random_masked_policy(seed)
    summary: dict[str, Any] = {"path": str(path), "seed": seed, "steps": 0, "frames": 0}

    def frames() -> Iterator[np.ndarray]:
        observations, infos = env.reset(seed=seed)
        returns = dict.fromkeys(env.agents, 0.0)
        summary.update(returns=returns, infos=infos)
        yield env.render()
        with tqdm(total=max_steps, unit="step", disable=not sys.stderr.isatty()) as bar:
            while env.agents and (max_steps is None or summary["steps"] < max_steps):
                observations, rewards, _, _, infos = env.step(policy(observations, env))
                for agent, reward in rewards.items():
                    returns[agent] = returns.get(agent, 0.0) + float(reward)
                summary["steps"] += 1
                summary["infos"] = infos
                bar.update()
                yield env.render()

    def counted(source: Iterator[np.ndarray]) -> Iterator[np.ndarray]:
        for frame in source:
            summary["frames"] += 1
            yield frame

    try:
        save_video(counted(frames()), path, fps=fps)
    finally:
        if owned:
            env.close()
    summary["episode_over"] = not env.agents
    return summary
