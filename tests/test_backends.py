"""The local backend's process pool: interrupted, closed early, or its driver killed."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


POOL_CLOSED_EARLY = """
import sys, time
from mrlsp_env import backends

def slow(i):
    time.sleep(0.05 if i == 0 else 5)
    return i

if __name__ == "__main__":
    for _ in range(int(sys.argv[1])):
        results = backends.map_unordered(slow, list(range(12)), workers=2)
        assert next(results) == 0
        results.close()  # the other 11 jobs are in flight or queued
    print("closed")
"""


@pytest.mark.parametrize("rounds", [4, pytest.param(50, marks=pytest.mark.slow)])
def test_local_pool_closed_early_stops_its_workers_quietly(tmp_path, rounds):
    # Python 3.11's pool thread raised InvalidStateError (printed as a Traceback) when
    # queued futures had been cancelled before the workers were stopped. 50 rounds failed
    # on that code 3 runs in 4 (about 3% a round); the default tier's 4 rounds are a smoke
    # test, the slow tier (run by CI) keeps the 50.
    script = tmp_path / "closed_early.py"
    script.write_text(POOL_CLOSED_EARLY)
    proc = subprocess.run(
        [sys.executable, str(script), str(rounds)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0 and proc.stdout.strip() == "closed", proc.stderr
    assert "Traceback" not in proc.stderr and "Error" not in proc.stderr, proc.stderr


ORPHAN_DRIVER = """
import os, sys, time
from pathlib import Path
from mrlsp_env import backends

def job(i):
    Path(sys.argv[1], f"{os.getpid()}.pid").touch()
    time.sleep(60)
    return i

if __name__ == "__main__":
    for _ in backends.map_unordered(job, list(range(4)), workers=2):
        pass
"""


def test_workers_exit_when_their_driver_is_killed(tmp_path):
    script = tmp_path / "driver.py"
    script.write_text(ORPHAN_DRIVER)
    pids = tmp_path / "pids"
    pids.mkdir()
    proc = subprocess.Popen(
        [sys.executable, str(script), str(pids)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    try:
        deadline = time.monotonic() + 60
        while len(list(pids.iterdir())) < 2:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        workers = [int(p.stem) for p in pids.iterdir()]
        proc.kill()  # SIGKILL: the driver cannot stop its workers itself
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        alive = workers
        while alive and time.monotonic() < deadline:
            time.sleep(0.1)
            alive = [pid for pid in workers if Path(f"/proc/{pid}").exists()]
        assert not alive, f"workers {alive} outlived their killed driver"
    finally:
        proc.kill()
