"""The Ray backend: same results as the local process pool (timing fields aside).

Every test here is in the slow tier (CI runs it): Ray's start-up takes seconds of the
default tier's budget. ``tests/test_runner.py`` keeps, in the default tier, the check that
the runner does not import Ray.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from benchmarks import run as bench
from mrlsp_env import backends
from tests.test_runner import ROOT, interrupt_and_resume, records, untimed

ray = pytest.importorskip("ray")

BYTE_IDENTICAL = ("LEADERBOARD.md", "leaderboard.csv", "paired.csv", "cost_vs_robots_maze.png")


@pytest.fixture(scope="module")
def ray_instance():
    """One local Ray instance for the module (starting one takes seconds)."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _settings(out, backend):
    return bench.Settings(
        worlds=("maze",),
        planners=("known_map", "optimistic"),
        robots=(1, 2),
        seeds="2000-2002",
        workers=2,
        backend=backend,
        out=out,
        small=True,
        max_cycles=150,
        progress=False,
    )


def _square(x):
    return x * x


@pytest.mark.slow  # a whole Ray start and stop; the module's shared instance covers the rest
def test_ray_instance_started_and_stopped_by_the_backend():
    # Before the module's fixture: map_unordered starts a local instance and stops it.
    assert not ray.is_initialized()
    got = list(backends.map_unordered(_square, [1, 2, 3], backend="ray", workers=1))
    assert sorted(got) == [1, 4, 9]
    assert not ray.is_initialized()


@pytest.mark.slow  # the backend test below maps over the same instance
def test_map_unordered_on_ray_yields_every_result(ray_instance):
    got = list(backends.map_unordered(_square, list(range(7)), backend="ray"))
    assert sorted(got) == [x * x for x in range(7)]


@pytest.mark.slow
def test_ray_backend_gives_the_local_results(ray_instance, tmp_path):
    local = bench.run_benchmark(_settings(tmp_path / "local", "local"))
    remote = bench.run_benchmark(_settings(tmp_path / "ray", "ray"))
    rs_local, rs_ray = records(local), records(remote)
    assert len(rs_local) == len(rs_ray) == 2 * 2 * 3
    assert untimed(rs_ray) == untimed(rs_local)
    assert all(r["error"] is None for r in rs_ray)
    for name in BYTE_IDENTICAL:
        assert (remote / name).read_bytes() == (local / name).read_bytes(), name
    assert (remote / "config.json").read_bytes() == (local / "config.json").read_bytes()
    # Resuming on the other backend runs nothing.
    before = (remote / "results.jsonl").read_text()
    bench.run_benchmark(_settings(remote, "local"))
    assert (remote / "results.jsonl").read_text() == before


@pytest.mark.slow  # generation on Ray
def test_generate_on_ray_writes_the_local_shards(ray_instance, tmp_path):
    from agents.learning import generate

    settings = generate.GenerateSettings(world="maze", small=True, max_cycles=40)
    seeds = [1000, 1001]
    generate.generate(settings, seeds, tmp_path / "local", workers=2, progress=False)
    generate.generate(settings, seeds, tmp_path / "ray", progress=False, backend="ray")
    for seed in seeds:
        with (
            np.load(generate.shard_path(tmp_path / "local", seed)) as a,
            np.load(generate.shard_path(tmp_path / "ray", seed)) as b,
        ):
            assert sorted(a.files) == sorted(b.files)
            for name in a.files:
                np.testing.assert_array_equal(a[name], b[name], err_msg=name)


@pytest.mark.slow  # Ray start-up, interrupt and resume
def test_sigint_on_ray_stops_cleanly_and_resumes(tmp_path):
    # A driver in a subprocess, with its own local Ray instance.
    interrupt_and_resume(tmp_path, "ray")


@pytest.mark.slow  # Ray start-up in a subprocess
def test_cli_on_ray(tmp_path):
    # `python -m` runs the module as __main__; its functions must still reach the workers.
    argv = ["--worlds", "maze", "--planners", "known_map", "--robots", "1", "--seeds", "2000"]
    argv += ["--small", "--out", str(tmp_path), "--workers", "1", "--backend", "ray"]
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks.run", *argv, "--no-progress"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    # The compact table: one maze row for the known-map planner, 1 of 1 reached the goal.
    assert result.stdout.startswith("maze, 1 seed:")
    assert any(line.split()[:2] == ["known_map", "1/1"] for line in result.stdout.splitlines())
    assert str(tmp_path / "LEADERBOARD.md") in result.stdout
    (record,) = records(tmp_path)
    assert record["success"] and record["error"] is None
