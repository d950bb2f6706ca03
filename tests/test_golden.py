"""The golden record (``tests/golden/``): worlds, env transcripts and planner episodes
for fixed seeds are what they were when it was written (``python -m tests.golden``)."""

import pytest

from tests import golden


@pytest.mark.parametrize("part", ["worlds", "transcripts", "panoramas", "decisions"])
def test_worlds_transcripts_panoramas_and_decisions_match_the_golden_record(part):
    diff = golden.differences(part, golden.COMPUTE[part]())
    assert not diff, golden.message(part, diff)


@pytest.mark.slow
def test_planner_episodes_match_the_golden_record():
    diff = golden.differences("episodes", golden.episodes())
    assert not diff, golden.message("episodes", diff)


def test_a_changed_world_fails_with_how_to_regenerate(monkeypatch):
    now = golden.world_fingerprints()
    now["office/full/2000"] = "0" * 64
    diff = golden.differences("worlds", now)
    assert diff == ["office/full/2000"]
    text = golden.message("worlds", diff)
    assert "python -m tests.golden --update worlds" in text and "version history" in text


def test_transcript_hash_sees_one_changed_step(monkeypatch):
    import mrlsp_env

    base = golden.transcript("maze", 1, False, steps=5)
    assert golden.transcript("maze", 1, False, steps=5) == base
    assert golden.transcript("maze", 1, False, steps=4) != base
    env_cls = type(mrlsp_env.maze_v0.parallel_env(num_robots=1))
    real_step = env_cls.step

    def nudged(self, actions):
        obs, rewards, *rest = real_step(self, actions)
        return obs, {a: r + 1e-12 for a, r in rewards.items()}, *rest

    monkeypatch.setattr(env_cls, "step", nudged)
    assert golden.transcript("maze", 1, False, steps=5) != base
