"""Distillation: training on the teachers' mean estimate (``train --teachers``)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from agents.learning import distill, generate, train
from agents.learning.estimator import SubgoalEstimator

SWEEPS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "sweeps"
OTHER = SWEEPS / "stem_office" / "office_s1.pt"


class _Data(SimpleNamespace):
    """The trainer's sample set as :func:`distill.teacher_labels` reads it."""

    def __len__(self) -> int:
        return len(self.images)


def _data(k: int = 7) -> _Data:
    """``k`` samples of one step with hand-set labels: samples 0-2 positive."""
    rng = np.random.default_rng(3)
    feasible = np.zeros(k, np.float32)
    feasible[:3] = 1.0
    return _Data(
        images=torch.from_numpy(rng.integers(0, 256, size=(k, 32, 128, 3), dtype=np.uint8)),
        maps=None,
        fields={
            "positions": torch.from_numpy((rng.normal(size=(k, 4)) * 20).astype(np.float32)),
            "prob_feasible": torch.from_numpy(feasible),
            "success_cost": torch.full((k,), 40.0),
            "exploration_cost": torch.full((k,), 90.0),
            # 7 frontiers, 3 positive: weights 7/6 and 7/8 (the labels module's rule).
            "positive_weight": torch.from_numpy(np.where(feasible > 0, 7 / 6, 0).astype("f4")),
            "negative_weight": torch.from_numpy(np.where(feasible > 0, 0, 7 / 8).astype("f4")),
        },
    )


def test_teacher_labels_are_the_teachers_mean_and_keep_class_weights():
    data = _data()
    images = data.images.numpy().copy()
    positions = data.fields["positions"].numpy().copy()
    one = SubgoalEstimator.load("office", precision="float32")
    two = SubgoalEstimator.load(OTHER, precision="float32")
    a, b = one.estimate(images, positions), two.estimate(images, positions)
    # Batches smaller than the set: the result must not depend on the batching.
    info = distill.teacher_labels(data, distill.load_teachers(["office", str(OTHER)], "office"), 3)
    for name, k in (("prob_feasible", 0), ("success_cost", 1), ("exploration_cost", 2)):
        np.testing.assert_allclose(
            data.fields[name].numpy(), (a[k] + b[k]) / 2, rtol=1e-5, atol=1e-6
        )
    want = np.array([7 / 6] * 3 + [7 / 8] * 4, np.float32)
    np.testing.assert_allclose(data.fields["positive_weight"].numpy(), want)
    np.testing.assert_allclose(data.fields["negative_weight"].numpy(), want)
    truth = np.arange(7) < 3
    assert info["samples"] == 7
    assert info["agreement"] == pytest.approx((((a[0] + b[0]) / 2 > 0.5) == truth).mean())


def test_teachers_of_another_world_or_bad_settings_are_refused():
    with pytest.raises(ValueError, match="maze networks; the data is office"):
        distill.load_teachers(["maze"], "office")
    with pytest.raises(FileNotFoundError):
        distill.load_teachers(["/nonexistent/net.pt"], "office")
    with_map = distill.load_teachers([str(SWEEPS / "map_office" / "office_map_s0.pt")], "office")
    data = _data(2)
    before = {name: value.clone() for name, value in data.fields.items()}
    with pytest.raises(ValueError, match="take map crops"):
        distill.teacher_labels(data, with_map)
    for name, value in before.items():  # nothing half-applied
        assert torch.equal(data.fields[name], value)
    with pytest.raises(ValueError, match="sequence of checkpoint paths"):
        train.TrainSettings(teachers="office")
    with pytest.raises(ValueError, match="sequence of checkpoint paths"):
        train.TrainSettings(teachers=5)
    with pytest.raises(ValueError, match="sequence of checkpoint paths"):
        train.TrainSettings(teachers=("office", 3))
    assert train.TrainSettings(teachers=[Path("a.pt")]).teachers == ("a.pt",)


def test_training_on_teachers_records_them_and_validates_on_generated_labels(tmp_path):
    small = generate.GenerateSettings(world="office", small=True, max_cycles=40)
    generate.generate(small, [1000, 1001], tmp_path, workers=0, progress=False)
    settings = train.TrainSettings(epochs=1, val_fraction=0.5, threads=1, teachers=("office",))
    # A teacher of another world is refused before anything is written.
    with pytest.raises(ValueError, match="maze networks"):
        train.train(tmp_path, tmp_path / "bad.pt", train.TrainSettings(teachers=("maze",)), False)
    assert not (tmp_path / "bad.pt").exists()
    meta = train.train(tmp_path, tmp_path / "student.pt", settings, progress=False)
    plain = train.train(
        tmp_path,
        tmp_path / "plain.pt",
        train.TrainSettings(epochs=1, val_fraction=0.5, threads=1),
        progress=False,
    )
    assert meta["distillation"]["teachers"] == ["office"]
    assert meta["distillation"]["samples"] == meta["split"]["train_samples"]
    assert plain["distillation"] is None
    # Same split and seed: only the training targets differ, not the validation set.
    assert meta["split"] == plain["split"]
    assert meta["final"]["val_positive_fraction"] == plain["final"]["val_positive_fraction"]
    a = torch.load(tmp_path / "student.pt", weights_only=True)["sha256"]
    b = torch.load(tmp_path / "plain.pt", weights_only=True)["sha256"]
    assert a != b


def test_model_card_names_the_teachers_of_a_distilled_network():
    from agents.learning import card
    from agents.learning.estimator import shipped_weights

    distilled = SWEEPS / "distilled_office" / "office_distilled.pt"
    lines = card._world_section("office", distilled, Path("/nonexistent"))
    label = [line for line in lines if line.startswith("- Labels (distillation")]
    assert len(label) == 1 and "mean estimate of 3 networks" in label[0]
    assert "`agents/learning/weights/office.pt`" in label[0] and "87.7%" in label[0]
    shipped = card._world_section("office", shipped_weights("office"), Path("/nonexistent"))
    assert not any(line.startswith("- Labels (distillation") for line in shipped)


def test_model_card_names_a_heavier_success_cost_term():
    from agents.learning import card
    from agents.learning.estimator import shipped_weights

    weighted = SWEEPS / "success_weight_office" / "office_sw4.pt"
    lines = card._world_section("office", weighted, Path("/nonexistent"))
    loss = [line for line in lines if line.startswith("- Loss (not in the paper)")]
    assert len(loss) == 1 and "weighted x 4 " in loss[0]
    assert any("--success-weight 4" in line for line in lines)
    shipped = card._world_section("office", shipped_weights("office"), Path("/nonexistent"))
    assert not any(line.startswith("- Loss (not in the paper)") for line in shipped)
