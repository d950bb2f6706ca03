"""The leaderboard runner survives SIGKILL at any moment and power cuts mid-line.

A small leaderboard (both small worlds, two planners, 1-2 robots, 3 seeds, 2 workers) is
started as a command, killed with SIGKILL, process group and all, at moments drawn from a
seeded generator (a random time after the start, or just after the k-th new record), and
started again with the same command, again and again; then it runs to the end. After every
kill the finished records are all still there, each episode once, and no worker outlives
its run; at the end the records are those of an uninterrupted run (timing fields aside).
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from benchmarks import run as bench
from benchmarks.records import record_key
from tests.test_runner import INTERRUPTED_CLI, PLANNERS, ROOT, records, settings, untimed

#: The command of :func:`tests.test_runner.settings`, run with 2 worker processes.
ARGV = [
    *("--worlds", "office", "maze", "--planners", "greedy", "stay", "--robots", "1", "2"),
    *("--seeds", "2000-2002", "--workers", "2", "--small", "--max-cycles", "40"),
    "--no-progress",
]
EPISODES = 2 * 2 * 2 * 3
TORN = "dropping a truncated last line"


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The records and tables of the same leaderboard run in one go."""
    out = tmp_path_factory.mktemp("uninterrupted")
    bench.run_benchmark(settings(out), planners=PLANNERS)
    return out


def whole_records(path: Path) -> list[dict]:
    """The records of the complete lines of ``path`` (a torn last line left out)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().split("\n")[:-1] if line.strip()]


def live_members(group: int) -> list[int]:
    """Processes of process group ``group`` that are still running (zombies aside)."""
    if not os.path.isdir("/proc/self"):
        try:
            os.killpg(group, 0)
        except ProcessLookupError:
            return []
        return [group]
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path("/proc", entry, "stat").read_text()
        except OSError:
            continue  # gone meanwhile
        state, _ppid, pgrp = stat.rsplit(")", 1)[1].split()[:3]
        if int(pgrp) == group and state != "Z":
            pids.append(int(entry))
    return pids


def start(out: Path, log: Path) -> subprocess.Popen:
    """Start the leaderboard command in a new session (its own process group)."""
    env = {k: v for k, v in os.environ.items() if k != "MRLSP_TEST_GATE"}
    with open(log, "ab") as err:
        return subprocess.Popen(
            [sys.executable, "-c", INTERRUPTED_CLI, *ARGV, "--out", str(out)],
            cwd=ROOT,
            env={**env, "PYTHONPATH": str(ROOT)},
            stdout=subprocess.DEVNULL,
            stderr=err,
            start_new_session=True,
        )


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the run and its workers; check none of them is left running."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass  # the run had ended and taken its workers with it
    proc.wait(timeout=30)
    deadline = time.monotonic() + 10
    while left := live_members(proc.pid):
        assert time.monotonic() < deadline, f"processes {left} outlived the killed run"
        time.sleep(0.02)


def wait_for_moment(proc, results: Path, done: int, rng: np.random.Generator) -> None:
    """Return at the kill moment drawn from ``rng`` (early if the run ends first)."""
    if rng.random() < 0.5:
        # Any moment: start-up, config, episodes, the final sort or the tables.
        until = time.monotonic() + rng.uniform(0.1, 4.0)
        while time.monotonic() < until and proc.poll() is None:
            time.sleep(0.01)
        return
    # Just after a record lands, with episodes in flight.
    k = int(rng.integers(1, 4))
    deadline = time.monotonic() + 90
    while len(whole_records(results)) < done + k and proc.poll() is None:
        assert time.monotonic() < deadline, "the run made no progress in 90 s"
        time.sleep(0.01)
    until = time.monotonic() + rng.uniform(0.0, 0.2)
    while time.monotonic() < until and proc.poll() is None:
        time.sleep(0.01)


def kill_and_resume(tmp_path: Path, uninterrupted: Path, kills: int, seed: int) -> None:
    """Kill the run ``kills`` times at random moments, then let it finish; check it."""
    rng = np.random.default_rng(seed)
    out, log = tmp_path / "killed", tmp_path / "stderr.log"
    results = out / "results.jsonl"
    reference = (uninterrupted / "results.jsonl").read_text().splitlines()
    torn = False
    for _ in range(kills):
        before = {record_key(r) for r in whole_records(results)}
        proc = start(out, log)
        try:
            wait_for_moment(proc, results, len(before), rng)
        finally:
            kill_group(proc)
        keys = [record_key(r) for r in whole_records(results)]
        assert len(keys) == len(set(keys)), "an episode was recorded twice"
        assert before <= set(keys), "a finished episode was lost"
        # A power cut in the middle of an append; a run killed during its start-up (on a
        # busy machine) has no records file to append to yet.
        if rng.random() < 0.25 and results.exists():
            line = reference[int(rng.integers(len(reference)))]
            with open(results, "a") as f:
                f.write(line[: int(rng.integers(1, len(line)))])
            torn = True
    done = len(whole_records(results))
    finished = subprocess.run(
        [sys.executable, "-c", INTERRUPTED_CLI, *ARGV, "--out", str(out)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert finished.returncode == 0, finished.stderr
    run_info = json.loads((out / "run_info.json").read_text())
    assert run_info["run"]["episodes_run"] == EPISODES - done  # the missing ones, no more
    rs = records(out)
    assert len(rs) == len({record_key(r) for r in rs}) == EPISODES
    assert untimed(rs) == untimed(records(uninterrupted))
    for name in ("LEADERBOARD.md", "leaderboard.csv", "paired.csv"):
        assert (out / name).read_bytes() == (uninterrupted / name).read_bytes(), name
    if torn:
        assert TORN in log.read_text() + finished.stderr


@pytest.mark.slow  # three subprocess kills and restarts; the power-cut test stays default
def test_three_kills_at_random_moments_then_resume(tmp_path, uninterrupted):
    kill_and_resume(tmp_path, uninterrupted, kills=3, seed=3)


@pytest.mark.slow  # about a minute: 20 starts of the command
def test_twenty_kills_at_random_moments_then_resume(tmp_path, uninterrupted):
    kill_and_resume(tmp_path, uninterrupted, kills=20, seed=20)


def test_power_cut_mid_line_is_repaired_and_the_run_completes(tmp_path, uninterrupted, caplog):
    out = tmp_path / "cut"
    bench.run_benchmark(settings(out, seeds="2000-2001"), planners=PLANNERS)
    results = out / "results.jsonl"
    done = {record_key(r) for r in records(out)}
    missing = next(
        line
        for line in (uninterrupted / "results.jsonl").read_text().splitlines()
        if record_key(json.loads(line)) not in done
    )
    with open(results, "a") as f:  # the append of an episode cut short
        f.write(missing[: len(missing) // 2])
    with caplog.at_level(logging.WARNING, logger="benchmarks.records"):
        bench.run_benchmark(settings(out), planners=PLANNERS)
    assert any(TORN in r.getMessage() and r.levelno == logging.WARNING for r in caplog.records)
    run_info = json.loads((out / "run_info.json").read_text())
    assert run_info["run"]["episodes_run"] == EPISODES - len(done)  # no finished one lost
    rs = records(out)
    assert len(rs) == len({record_key(r) for r in rs}) == EPISODES
    assert untimed(rs) == untimed(records(uninterrupted))
