"""The soak benchmark: a tiny soak writes results whose counts add up; exceptions are counted."""

from __future__ import annotations

import json

import pytest

from benchmarks import soak
from mrlsp_env.envs.navigation import NavigationEnv

PHASES = ("small_random", "full_random", "planner")


@pytest.mark.slow  # every phase, ~20 s; the next test keeps a soak in the default tier
def test_tiny_soak_writes_results_whose_counts_add_up(tmp_path):
    argv = [
        "--small-episodes=6",
        "--full-episodes=2",
        "--planner-episodes=1",
        "--max-cycles-small=5",
        "--max-cycles-full=5",
        "--max-cycles-planner=3",
        f"--out={tmp_path}",
        "--no-progress",
    ]
    assert soak.main(argv) == 0
    result = json.loads((tmp_path / "soak.json").read_text(encoding="utf-8"))
    page = (tmp_path / "soak.md").read_text(encoding="utf-8")
    assert result["command"] == "python -m benchmarks.soak " + " ".join(argv)
    for key in ("commit", "provenance", "date", "machine"):
        assert result[key]
    assert result["complete"] is True
    assert set(result["phases"]) == set(PHASES)
    planned = {"small_random": (6, 5), "full_random": (2, 5), "planner": (1, 3)}
    for name, (episodes, cycles) in planned.items():
        phase = result["phases"][name]
        assert phase["status"] == "done"
        assert phase["episodes"] == phase["episodes_planned"] == episodes
        assert sum(phase["mix"].values()) == episodes
        assert episodes <= phase["steps"] <= episodes * cycles  # team steps
        assert phase["crashes"] == phase["unexpected_exceptions"] == 0
        assert phase["first_exceptions"] == []
        assert phase["steps_per_s"] > 0 and phase["episodes_per_s"] > 0
        assert phase["rss_growth_mb"] == phase["rss_end_mb"] - phase["rss_start_mb"]
        assert len(phase["rss_samples_mb"]) == min(episodes, soak.RSS_SAMPLES)
        assert phase["title"] in page
    # Six small episodes cover both worlds and all three team sizes.
    assert set(result["phases"]["small_random"]["mix"]) == {
        f"{world} {robots}" for world in ("office", "maze") for robots in (1, 2, 3)
    }
    assert set(result["phases"]["planner"]["mix"]) == {"office 1 lsa_lsp"}
    totals = result["totals"]
    assert totals["episodes"] == 9
    assert totals["steps"] == sum(result["phases"][p]["steps"] for p in PHASES)
    assert totals["crashes"] == totals["unexpected_exceptions"] == 0
    memory = result["memory"]
    assert memory["raw_growth_mb"] == memory["end_mb"] - memory["baseline_mb"]
    if memory["malloc_trim"]:  # glibc: the acceptance reads the memory in use
        in_use = memory["end_trimmed_mb"] - memory["baseline_trimmed_mb"]
        assert memory["growth_mb"] == memory["trimmed_growth_mb"] == in_use
    else:
        assert memory["growth_mb"] == memory["raw_growth_mb"]
    assert memory["passed"] is (memory["growth_mb"] < soak.MEMORY_LIMIT_MB)
    assert totals["passed"] is memory["passed"] is True  # main returned 0
    assert "Acceptance PASSED" in page


def test_an_exception_in_env_step_is_counted_and_the_soak_goes_on(monkeypatch):
    step = NavigationEnv.step

    def failing_step(self, actions):
        if self.cfg.num_robots == 2:
            raise RuntimeError("injected fault")
        return step(self, actions)

    monkeypatch.setattr(NavigationEnv, "step", failing_step)
    # Memory is the slow test's subject; here each of the 21 readings would collect the
    # whole heap of a test worker (seconds in all).
    monkeypatch.setattr(soak, "memory_reading", lambda: (100.0, 100.0))
    statuses, pages = [], []
    head = {"command": "soak", "commit": "abc", "date": "today", "machine": "here"}

    def write(partial):
        statuses.append({name: p["status"] for name, p in partial["phases"].items()})
        pages.append(soak.markdown({**head, **partial}))

    settings = soak.SoakSettings(
        small_episodes=6,
        full_episodes=0,
        planner_episodes=0,
        max_cycles_small=5,
        progress=False,
    )
    result = soak.run_soak(settings, write)
    phase = result["phases"]["small_random"]
    # Episodes 2 and 3 (office and maze with 2 robots) fail at their first step.
    assert phase["episodes"] == 6
    assert phase["crashes"] == phase["unexpected_exceptions"] == 2
    assert phase["crash_stages"] == {"step": 2}
    assert [e["episode"] for e in phase["first_exceptions"]] == [2, 3]
    first = phase["first_exceptions"][0]
    assert (first["type"], first["message"], first["robots"]) == (
        "RuntimeError",
        "injected fault",
        2,
    )
    assert "injected fault" in first["traceback"]
    assert 4 <= phase["steps"] <= 4 * 5  # the other four episodes ran
    assert result["totals"]["passed"] is False
    # Partial results before and after each phase, then the totals.
    assert statuses[0] == {"small_random": "running"}
    assert statuses[1] == {"small_random": "done"}
    assert statuses[-1] == dict.fromkeys(PHASES, "done")
    assert "**Status: running**" in pages[0] and "not finished" in pages[0]
    assert "Acceptance FAILED" in pages[-1] and "injected fault" in pages[-1]
