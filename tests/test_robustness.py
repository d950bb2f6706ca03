"""Robustness of what the project reads back: hostile pickles, torn shards (issue 18)."""

from __future__ import annotations

import io
import logging
from pathlib import Path

import numpy as np
import pytest
import torch

from agents.learning import checkpoint, generate, shards
from agents.weights_file import CheckpointError


class _Hostile:
    """Unpickling this creates the file ``marker``: code that must never run."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def _hostile_file(path: Path, header: dict, marker: Path) -> Path:
    buffer = io.BytesIO()
    torch.save({**header, "state_dict": {"w": torch.zeros(1)}, "x": _Hostile(marker)}, buffer)
    path.write_bytes(buffer.getvalue())
    return path


def test_the_hostile_pickle_does_run_when_pickle_is_trusted(tmp_path):
    # The check below means something: a plain unpickling would run the code.
    marker = tmp_path / "ran"
    path = _hostile_file(tmp_path / "h.pt", {}, marker)
    torch.load(path, weights_only=False)
    assert marker.exists()


def test_weights_and_policy_files_with_a_hostile_pickle_are_refused_unrun(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents.rl.policy import load_policy

    marker = tmp_path / "ran"
    net = _hostile_file(tmp_path / "net.pt", {"format": "mrlsp-subgoalnet", "version": 1}, marker)
    with pytest.raises(CheckpointError, match="weights-only"):
        checkpoint.load_checkpoint(net)
    policy = _hostile_file(tmp_path / "policy.pt", {"format": "mrlsp-rl-policy"}, marker)
    with pytest.raises(CheckpointError, match="weights-only"):
        load_policy(policy)
    assert not marker.exists()


def test_a_data_shard_holding_pickled_objects_is_never_unpickled(tmp_path):
    marker = tmp_path / "ran"
    bad = tmp_path / "shard_1000.npz"
    arrays = {name: np.zeros(1, np.float32) for name in generate.SAMPLE_FIELDS}
    arrays["images"] = np.array([_Hostile(marker)], dtype=object)
    np.savez(bad, **arrays, episode=np.zeros(3))
    assert shards.read_shard(bad) is None  # unreadable, not unpickled
    assert not marker.exists()


def test_a_torn_shard_is_generated_again_with_a_warning(tmp_path, caplog):
    settings = generate.GenerateSettings(world="maze", small=True, max_cycles=30)
    generate.generate(settings, [1000, 1001], tmp_path, workers=0, progress=False)
    good = generate.load_shards(tmp_path)
    shard = generate.shard_path(tmp_path, 1001)
    shard.write_bytes(shard.read_bytes()[: shard.stat().st_size // 2])  # a power cut
    with pytest.raises(FileNotFoundError, match="seed 1001 .* missing or unreadable"):
        generate.load_shards(tmp_path)
    with caplog.at_level(logging.WARNING, logger="agents.learning.generate"):
        manifest = generate.generate(settings, [1000, 1001], tmp_path, workers=0, progress=False)
    assert manifest["last_run"]["maps"] == 1
    assert "generated again: seeds [1001]" in caplog.text
    again = generate.load_shards(tmp_path)
    for name in generate.SAMPLE_FIELDS:
        np.testing.assert_array_equal(again[name], good[name])
