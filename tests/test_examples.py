"""Each example runs end to end in a subprocess, at a tiny size."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_generate_worlds_example(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "generate_worlds.py"),
            "--small",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "office" in result.stdout and "maze" in result.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["maze_1000.png", "office_1000.png"]


def test_subgoal_properties_example(tmp_path):
    out = tmp_path / "subgoals.png"
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "subgoal_properties.py"),
            "--small",
            "--seed",
            "1000",
            "--steps",
            "5",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "subgoals; saved" in result.stdout and "P_S" in result.stdout
    assert out.stat().st_size > 10_000


@pytest.mark.slow  # a whole MR-LSP episode's video; tests/test_runner.py's test_video stays default
def test_mrlsp_video_example(tmp_path):
    out = tmp_path / "mrlsp.gif"
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "mrlsp_video.py"),
            "--small",
            "--robots",
            "2",
            "--seed",
            "1000",
            "--samples",
            "500",
            "--max-steps",
            "8",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    )
    assert "saved" in result.stdout
    assert out.stat().st_size > 1000


@pytest.mark.slow  # a subprocess that trains PPO
def test_rl_small_example(tmp_path):
    pytest.importorskip("sb3_contrib")
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "rl_small.py"),
            "--timesteps",
            "400",
            "--episodes",
            "1",
            "--max-cycles",
            "30",
            "--out",
            str(tmp_path / "rl"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    assert "random" in result.stdout and "ppo" in result.stdout
    assert (tmp_path / "rl" / "policy.pt").exists() and (tmp_path / "rl" / "curves.png").exists()
