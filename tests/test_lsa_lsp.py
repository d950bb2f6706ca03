"""LSA-LSP agent: learned properties, LSP costs and assignment; a tiny end-to-end run."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from agents.lsa_lsp import LSALSPAgent
from agents.optimistic import OptimisticAgent
from agents.protocol import TaskInfo
from benchmarks.run import EpisodeSpec, run_episode
from mrlsp_env import maze_v0, office_v0
from mrlsp_env.maps.maze import MazeConfig
from mrlsp_env.maps.office import OfficeConfig

#: The reference decision rule: no tie tolerance, no commitment, no watchdog.
REFERENCE_RULE = {"tie_tolerance": None, "commit_margin": None, "watchdog_window": None}

SMALL = {
    "office": (office_v0, OfficeConfig.small, {}),
    "maze": (maze_v0, MazeConfig.small, {"goal_radius_steps": 1.0}),
}


class ConstantEstimator:
    """Every subgoal gets the same properties; counts what it is asked."""

    def __init__(self, prob: float = 1.0, success: float = 0.0, exploration: float = 0.0):
        self.values = (prob, success, exploration)
        self.calls: list[int] = []

    def estimate(self, images, positions):
        assert images.dtype == np.uint8 and images.shape[1:] == (32, 128, 3)
        assert positions.shape == (len(images), 4)
        self.calls.append(len(images))
        k = len(images)
        return tuple(np.full(k, v, dtype=np.float64) for v in self.values)


def _env(world: str, robots: int, camera: bool = True):
    module, config, kwargs = SMALL[world]
    return module.parallel_env(
        num_robots=robots, camera=camera, world_config=config(), max_cycles=300, **kwargs
    )


@pytest.mark.parametrize("world", ["office", "maze"])
@pytest.mark.parametrize("seed", [1000, 1001, 1002])
def test_certain_success_everywhere_makes_the_optimistic_decisions(world, seed):
    # With P_S = 1 and R_S = 0 for every subgoal, the LSP cost of heading first for s is
    # d(s) + d_goal(s): the optimistic cost. One robot with the reference decision rule
    # (no tie tolerance, no commitment, no watchdog) must then act exactly alike.
    env = _env(world, 1)
    observations, _ = env.reset(seed=seed)
    task = TaskInfo.from_env(env)
    lsp = LSALSPAgent(estimator=ConstantEstimator(), **REFERENCE_RULE)
    opt = OptimisticAgent()
    lsp.reset(task)
    opt.reset(task)
    steps = 0
    while env.agents:
        a, b = lsp.act(observations), opt.act(observations)
        assert a == b, f"step {steps}"
        observations, *_ = env.step(a)
        steps += 1
    assert steps > 3


def test_each_frontier_is_evaluated_once_in_one_batch_per_step():
    env = _env("office", 2)
    observations, _ = env.reset(seed=1003)
    estimator = ConstantEstimator(prob=0.5, success=10.0, exploration=20.0)
    agent = LSALSPAgent(estimator=estimator)
    agent.reset(TaskInfo.from_env(env))
    steps = 0
    seen: set[int] = set()
    while env.agents and steps < 60:
        calls_before = len(estimator.calls)
        agent.act(observations)
        assert len(estimator.calls) - calls_before <= 1
        new = set(agent.last_props) - seen
        if len(estimator.calls) > calls_before:
            assert estimator.calls[-1] == len(new)
        else:
            assert not new
        seen |= set(agent.last_props)
        observations, *_ = env.step(agent.act(observations))
        steps += 1
    assert agent.stats["subgoals_evaluated"] == sum(estimator.calls) == len(seen)


def test_clear_errors():
    env = _env("office", 1, camera=False)
    observations, _ = env.reset(seed=1000)
    task = TaskInfo.from_env(env)
    agent = LSALSPAgent(estimator=ConstantEstimator())
    with pytest.raises(RuntimeError, match="reset"):
        agent.act(observations)
    agent.reset(task)
    with pytest.raises(ValueError, match="camera=True"):
        agent.act(observations)
    with pytest.raises(ValueError, match="world=None"):
        agent.reset(task, world=env.world)
    anonymous = TaskInfo(**{**task.__dict__, "world_kind": None})
    with pytest.raises(ValueError, match="needs weights"):
        LSALSPAgent().reset(anonymous)
    with pytest.raises(ValueError, match="max_subgoals"):
        LSALSPAgent(max_subgoals=0)


def test_an_ensemble_of_one_network_twice_decides_as_that_network():
    # Known property: the mean of identical estimates is that estimate, so the planner's
    # decisions are the same step for step.
    from mrlsp_env import make

    def actions(weights):
        env = make("office", small=True, num_robots=1, camera=True, max_cycles=40)
        observations, _ = env.reset(seed=1003)
        agent = LSALSPAgent(weights=weights)
        agent.reset(TaskInfo.from_env(env))
        taken = []
        while env.agents:
            step = agent.act(observations)
            taken.append(tuple(sorted(step.items())))
            observations, *_ = env.step(step)
        env.close()
        assert agent.stats["subgoals_evaluated"] > 10  # the network decided these steps
        return taken

    assert actions(("office", "office")) == actions("office")
    with pytest.raises(ValueError, match="names no network"):
        LSALSPAgent(weights=[])
    with pytest.raises(TypeError, match="a list of those"):
        LSALSPAgent(weights=["office", 3])


def test_tiny_end_to_end_generate_train_plan(tmp_path):
    from agents.learning import generate, train
    from agents.learning.checkpoint import load_checkpoint

    settings = generate.GenerateSettings(world="office", small=True, max_cycles=150)
    manifest = generate.generate(settings, [1000, 1001], tmp_path / "data", workers=0)
    assert manifest["total_samples"] > 0 and set(manifest["maps"]) == {"1000", "1001"}
    # Resuming finds both shards and regenerates nothing.
    stamp = generate.shard_path(tmp_path / "data", 1000).stat().st_mtime_ns
    again = generate.generate(settings, [1000, 1001], tmp_path / "data", workers=0)
    assert again["last_run"]["maps"] == 0
    assert generate.shard_path(tmp_path / "data", 1000).stat().st_mtime_ns == stamp

    out = tmp_path / "net.pt"
    meta = train.train(
        tmp_path / "data", out, train.TrainSettings(epochs=1, val_fraction=0.5), progress=False
    )
    assert len(meta["history"]) == 1 and meta["split"]["val_maps"] in ([1000], [1001])
    assert (tmp_path / "net.pt.metrics.jsonl").read_text().count("\n") == 1
    load_checkpoint(out)
    # Same seed, same network.
    out2 = tmp_path / "net2.pt"
    train.train(
        tmp_path / "data", out2, train.TrainSettings(epochs=1, val_fraction=0.5), progress=False
    )
    import torch

    a = torch.load(out, weights_only=True)["sha256"]
    b = torch.load(out2, weights_only=True)["sha256"]
    assert a == b

    plays_an_episode(out, robots=1)


def plays_an_episode(weights, robots: int) -> None:
    """LSA-LSP with ``weights`` plays small office map 1002 without an error."""
    spec = EpisodeSpec(
        "office",
        "lsa_lsp",
        robots,
        1002,
        small=True,
        factory=functools.partial(LSALSPAgent, weights=weights),
    )
    record = run_episode(spec)
    assert record["error"] is None, record["error"]
    assert record["steps"] > 0


def test_learned_driver_makes_dagger_data_that_trains_beside_the_optimistic_data(tmp_path):
    import json

    from agents.learning import generate, train
    from agents.learning.checkpoint import load_checkpoint
    from agents.learning.estimator import shipped_weights

    with pytest.raises(ValueError, match="driver must be one of"):
        generate.GenerateSettings(driver="rl")
    with pytest.raises(ValueError, match="driver_weights is for the learned drivers"):
        generate.GenerateSettings(driver_weights="x.pt")
    plain = generate.GenerateSettings(world="office", small=True, max_cycles=80)
    assert "driver" not in plain.to_json()  # older manifests still match
    dagger = generate.GenerateSettings(world="office", small=True, max_cycles=80, driver="lsa_lsp")
    digest = load_checkpoint(shipped_weights("office"))[1]["sha256"]
    assert dagger.to_json()["driver_weights_sha256"] == digest
    # On small map 1004 the optimistic planner takes 6 steps, LSA-LSP 7.
    generate.generate(plain, [1000, 1004], tmp_path / "plain", workers=0, progress=False)
    generate.generate(dagger, [1000, 1004], tmp_path / "dagger", workers=0, progress=False)
    with pytest.raises(ValueError, match="other settings"):
        generate.generate(plain, [1002], tmp_path / "dagger", workers=0, progress=False)
    a = generate.load_shards(tmp_path / "plain")
    b = generate.load_shards(tmp_path / "dagger")
    assert len(b["seed"]) > 0
    # Another planner drives: its episode (and so its samples) differ where its path does.
    steps = {
        name: json.loads((tmp_path / name / "manifest.json").read_text())["maps"]["1004"]["steps"]
        for name in ("plain", "dagger")
    }
    assert steps == {"plain": 6, "dagger": 7}
    assert len(a["seed"]) != len(b["seed"])

    settings = train.TrainSettings(epochs=1, val_fraction=0.5)
    meta = train.train(
        [tmp_path / "plain", tmp_path / "dagger"], tmp_path / "both.pt", settings, progress=False
    )
    assert meta["split"]["train_samples"] + meta["split"]["val_samples"] == len(a["seed"]) + len(
        b["seed"]
    )
    assert [f["folder"] for f in meta["data"]["folders"]] == [
        str(tmp_path / "plain"),
        str(tmp_path / "dagger"),
    ]
    assert meta["data"]["samples_total"] == len(a["seed"]) + len(b["seed"])
    # Data of another world does not mix in.
    maze = generate.GenerateSettings(world="maze", small=True, max_cycles=40)
    generate.generate(maze, [1000], tmp_path / "maze", workers=0, progress=False)
    with pytest.raises(ValueError, match="world='maze'|world"):
        train.train([tmp_path / "plain", tmp_path / "maze"], tmp_path / "x.pt", settings, False)
    assert not (tmp_path / "x.pt").exists()
    assert json.loads((tmp_path / "dagger" / "manifest.json").read_text())["settings"][
        "driver"
    ] == ("lsa_lsp")
