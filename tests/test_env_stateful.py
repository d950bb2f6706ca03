"""Stateful property tests of the navigation env (tracker issue 18).

A hypothesis :class:`~hypothesis.stateful.RuleBasedStateMachine` builds small worlds of
both kinds with 1-3 robots (camera on in some, with an 8 x 32 panorama), resets them with
drawn seeds (also mid-episode, and after the episode ended), and steps them with legal
actions (from ``action_mask``), arbitrary actions in range, and an oracle that drives the
team toward the goal (so that episodes also end in success). After every step it checks
the env card (``mrlsp_env.envs.card``):

* the team map: a known cell never becomes unknown again, never changes its value, agrees
  with the true map (the laser is perfect), and is one read-only array shared by every
  robot's observation;
* motion: every robot stands on a free cell of the true map (from ``pose`` and from
  ``sim_state``), ``pose`` and ``robots`` agree, a move either lands ``step_cells`` along
  its bearing (segment clear in the true map) or is blocked (segment not clear: the robot
  stays and travels nothing), a move allowed by ``action_mask`` is never blocked, "stay"
  stays, and the heading is the bearing of the last move;
* distances: ``distance_m`` never decreases and grows by 0 or one step length,
  ``team_distance_m`` is their sum;
* termination: terminated exactly when a robot is within ``goal_radius_cells`` of the goal
  with a clear straight line (``success``; ``first_arrival`` is the lowest such index and
  ``cost_m`` its distance, ``inf`` before); truncated exactly when it did not terminate and
  a robot travelled more than ``max_distance_cells`` or ``max_cycles`` steps were taken;
  the flags are the same for every robot and the agents are gone afterwards (``step``
  then raises and changes nothing);
* rewards: one team reward; every step costs ``-step_cells * res`` except the arrival
  step, and the episode's rewards sum to minus ``cost_m`` on success (and to minus the
  elapsed time on truncation); with ``shaping_coef > 0`` the extra term is
  ``shaping_coef * (phi' - phi)``, ``phi`` minus the optimistic distance [m] of the closest
  robot to the goal and 0 at success;
* every observation is in its observation space and ``env.state()`` in ``env.state_space``.

The default run is short (:data:`FAST`, about 15 programs of 30 steps); ``-m slow`` runs a
longer one (:data:`LONG`). Both are derandomized and use no example database. A
coverage count checks that the runs reached every kind of episode end. Hypothesis also
draws some values from the constants of the project's modules that happen to be loaded
(:func:`_no_local_constants`), which would make the runs' programs depend on which other
test files a worker collected and on constants anywhere in the package; the runs pin that
pool empty, so their programs depend only on this file, the environment and Hypothesis.
"""

from __future__ import annotations

import contextlib
import math
from collections import Counter
from collections.abc import Iterator
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
    run_state_machine_as_test,
)

import mrlsp_env
from mrlsp_env import grid, sensing
from mrlsp_env.maps.world import FREE, OCCUPIED, UNKNOWN
from tests.test_env import greedy_actions

settings.register_profile(
    "env-stateful-fast",
    max_examples=15,
    stateful_step_count=30,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "env-stateful-long",
    parent=settings.get_profile("env-stateful-fast"),
    max_examples=100,
    stateful_step_count=60,
)
#: The default-tier settings (a few seconds).
FAST = settings.get_profile("env-stateful-fast")
#: The ``-m slow`` settings.
LONG = settings.get_profile("env-stateful-long")

#: What the runs reached (checked after a run, so that the test cannot become vacuous).
COVERAGE: Counter[str] = Counter()

CAMERA = {"camera_height_px": 8, "camera_width_px": 32, "camera_threads": 1}

SEEDS = st.one_of(
    st.integers(0, 60),
    st.integers(1000, 1499),
    st.integers(2000, 2099),
    st.integers(0, 2**63 - 1),
)

CONFIGS = st.fixed_dictionaries(
    {
        "world": st.sampled_from(["office", "maze"]),
        "num_robots": st.integers(1, 3),
        "camera": st.booleans(),
        "max_cycles": st.one_of(st.just(2500), st.integers(1, 40)),
        "max_distance_cells": st.one_of(st.just(4000.0), st.floats(3.0, 60.0)),
        "num_headings": st.sampled_from([16, 8, 5]),
        "step_cells": st.sampled_from([1.8, 1.3]),
        "shaping_coef": st.sampled_from([0.0, 0.5]),
    }
)

TOL = 1e-9


def _angle_gap(a: float, b: float) -> float:
    return abs(math.atan2(math.sin(a - b), math.cos(a - b)))


class EnvMachine(RuleBasedStateMachine):
    """Random programs of ``make`` / ``reset`` / ``step`` against the env card."""

    def __init__(self) -> None:
        super().__init__()
        self.env = None

    # ---- model of the episode ---------------------------------------------------------

    def _make(self, config: dict) -> None:
        config = dict(config)
        world = config.pop("world")
        extra = CAMERA if config["camera"] else {}
        self.config = config
        self.env = mrlsp_env.make(world, small=True, **config, **extra)
        spec = self.env.task_spec
        self.res = spec["resolution_m"]
        self.step_m = spec["step_cells"] * self.res
        self.radius = spec["goal_radius_cells"]
        self.headings = spec["num_headings"]
        assert spec["camera"] == config["camera"]
        COVERAGE[f"world={world}"] += 1
        COVERAGE[f"robots={config['num_robots']}"] += 1
        if config["camera"]:
            COVERAGE["camera"] += 1

    def _potential(self) -> float:
        """Minus the optimistic distance [m] of the closest robot to the goal (card)."""
        env = self.env
        dist = grid.distance_field(env.sim_state.known != OCCUPIED, [env.world.goal_cell])
        cells = env.sim_state.cells
        best = float(dist[cells[:, 0], cells[:, 1]].min())
        assert math.isfinite(best)  # the goal is reachable in truth, so optimistically too
        return -best * self.res

    def _near_and_clear(self) -> list[int]:
        """Robots within the goal radius of the goal with a clear line (the goal rule)."""
        env = self.env
        goal = np.array(env.world.goal_cell, dtype=np.float64)
        out = []
        for i, pos in enumerate(env.sim_state.positions):
            offset = pos - goal
            if (offset * offset).sum() <= self.radius**2:
                if sensing.segment_clear(env.world.occupancy, pos, goal):
                    out.append(i)
                else:
                    COVERAGE["near_but_blocked"] += 1
        return out

    def _reset(self, **kwargs) -> None:
        env = self.env
        if env.agents:
            COVERAGE["reset_mid_episode"] += 1
        obs, infos = env.reset(**kwargs)
        assert env.agents == env.possible_agents
        assert list(obs) == env.possible_agents and list(infos) == env.possible_agents
        state = env.sim_state
        start = np.array(env.world.start_cell, dtype=np.float64)
        assert (state.positions == start).all(), "every robot starts at the world's start"
        known = state.known != UNKNOWN
        assert known.any() and (state.known[known] == env.world.occupancy[known]).all()
        self.known = state.known.copy()
        self.obs, self.infos = obs, infos
        self.distances = np.zeros(len(env.possible_agents))
        self.reward_sum = 0.0
        self.steps = 0
        self.phi = self._potential() if self.config["shaping_coef"] else 0.0
        near = self._near_and_clear()
        self.first = near[0] if near else -1  # a start inside the goal radius has arrived
        for agent, info in infos.items():
            assert info["steps"] == 0 and info["distance_m"] == 0.0
            assert info["team_distance_m"] == 0.0
            assert info["world_seed"] == env.world.seed
            assert info["success"] == bool(near)
            assert info["cost_m"] == (0.0 if near else math.inf)
            assert info["first_arrival"] == (env.possible_agents.index(agent) == self.first)
            assert isinstance(info["success"], bool)
        if "seed" in kwargs and "options" not in kwargs and env.world_seeds is None:
            assert env.world.seed == kwargs["seed"]
        if "options" in kwargs:
            assert env.world.seed == kwargs["options"]["world_seed"]
        self._check_observations(obs, env.possible_agents)

    def _step(self, actions: dict) -> None:
        env = self.env
        agents = list(env.agents)
        before = env.sim_state
        old_obs = self.obs
        result = env.step(actions)
        self.steps += 1
        self._check_step(agents, actions, before, old_obs, *result)

    # ---- the checks ------------------------------------------------------------------

    def _check_observations(self, obs: dict, agents: list[str]) -> None:
        env = self.env
        state = env.sim_state
        maps = [obs[a]["map"] for a in agents]
        assert all(m is maps[0] for m in maps), "one shared team map"
        assert not maps[0].flags.writeable
        assert np.array_equal(maps[0], state.known)
        world = env.world
        occupancy = world.occupancy
        rows, cols = occupancy.shape
        goal_xy = np.array([world.goal.x, world.goal.y], dtype=np.float32)
        for agent in agents:
            o = obs[agent]
            assert env.observation_space(agent).contains(o), agent
            assert ("panorama" in o) == self.config["camera"]
            assert o["action_mask"][self.headings] == 1, "stay is always allowed"
            assert np.array_equal(o["goal"], goal_xy)
            i = env.possible_agents.index(agent)
            # The cell from the float32 pose, unless it lies within rounding of a cell
            # border (then the float64 position below decides).
            y, x = float(o["pose"][1]) / self.res, float(o["pose"][0]) / self.res
            if min(abs(y % 1 - 0.5), abs(x % 1 - 0.5)) > 1e-4:
                row, col = math.floor(y + 0.5), math.floor(x + 0.5)
                assert 0 <= row < rows and 0 <= col < cols
                assert occupancy[row, col] == FREE, f"{agent} stands on an occupied cell"
            assert np.array_equal(o["robots"][i], o["pose"][:2])
            xy = state.positions[i, ::-1] * self.res
            assert np.allclose(o["pose"][:2], xy, rtol=1e-6, atol=1e-5), "pose is not position"
        cells = state.cells
        assert ((cells >= 0) & (cells < (rows, cols))).all()
        assert (occupancy[cells[:, 0], cells[:, 1]] == FREE).all(), "a robot on an occupied cell"
        global_state = env.state()
        assert global_state.dtype == np.int8 and env.state_space.contains(global_state)
        assert np.array_equal(global_state[0], state.known)
        assert np.array_equal(global_state[1], occupancy)
        assert global_state[2].sum() == len(env.possible_agents)
        assert global_state[3].sum() == 1 and global_state[3][world.goal_cell] == 1

    def _check_step(self, agents, actions, before, old_obs, obs, rewards, terms, truncs, infos):
        env = self.env
        state = env.sim_state
        world = env.world
        n = len(agents)
        for name, out in (("obs", obs), ("rewards", rewards), ("terms", terms)):
            assert list(out) == agents, name
        assert list(truncs) == agents and list(infos) == agents

        # The team map only gains cells, and they hold the truth.
        known_before = self.known != UNKNOWN
        known_now = state.known != UNKNOWN
        assert known_now[known_before].all(), "a known cell became unknown"
        assert (state.known[known_before] == self.known[known_before]).all()
        assert (state.known[known_now] == world.occupancy[known_now]).all()
        self.known = state.known.copy()

        # Motion.
        offsets = sensing.move_offsets(env.cfg.step_cells, self.headings)
        increments = state.travelled_cells - before.travelled_cells
        for i, agent in enumerate(agents):
            a = int(actions[agent])
            old, new = before.positions[i], state.positions[i]
            yaw = float(obs[agent]["pose"][2])
            old_yaw = float(old_obs[agent]["pose"][2])
            if a == self.headings:
                assert (new == old).all() and increments[i] == 0.0
                assert _angle_gap(yaw, old_yaw) < 1e-5
                continue
            target = old + offsets[a]
            clear = sensing.segment_clear(world.occupancy, old, target)
            if clear:
                assert np.allclose(new, target, rtol=0, atol=1e-9), f"{agent} moved wrong"
                assert increments[i] == pytest.approx(env.cfg.step_cells, abs=TOL)
                assert _angle_gap(yaw, 2 * math.pi * a / self.headings) < 1e-5
            else:
                COVERAGE["blocked"] += 1
                assert (new == old).all() and increments[i] == 0.0
                assert _angle_gap(yaw, old_yaw) < 1e-5
            if old_obs[agent]["action_mask"][a]:
                assert clear, f"{agent}: a move the action mask allows was blocked"

        # Distances.
        distances = np.array([infos[a]["distance_m"] for a in agents])
        assert (distances >= self.distances[:n]).all(), "a distance decreased"
        assert np.allclose(distances, state.travelled_cells * self.res, rtol=1e-12, atol=0)
        self.distances = distances
        for agent in agents:
            info = infos[agent]
            assert info["team_distance_m"] == pytest.approx(distances.sum(), rel=1e-12, abs=TOL)
            assert info["steps"] == self.steps == state.steps
            assert info["world_seed"] == world.seed

        # Termination and truncation.
        assert len(set(terms.values())) == 1 and len(set(truncs.values())) == 1
        terminated, truncated = terms[agents[0]], truncs[agents[0]]
        arrived = self.first >= 0
        if not arrived:
            near = self._near_and_clear()
            if near:
                self.first = near[0]
        success = self.first >= 0
        assert terminated == success, "termination disagrees with the goal rule"
        over = bool(state.travelled_cells.max() > env.cfg.max_distance_cells)
        out_of_steps = self.steps >= env.cfg.max_cycles
        assert truncated == (not success and (over or out_of_steps)), "truncation rule"
        for i, agent in enumerate(agents):
            info = infos[agent]
            assert info["success"] == success
            assert info["first_arrival"] == (i == self.first)
            if success:
                assert info["cost_m"] == pytest.approx(distances[self.first], rel=1e-12)
            else:
                assert info["cost_m"] == math.inf

        # Rewards.
        assert len(set(rewards.values())) == 1, "one team reward"
        reward = rewards[agents[0]]
        if self.config["shaping_coef"]:
            phi = 0.0 if success else self._potential()
            reward -= self.config["shaping_coef"] * (phi - self.phi)
            self.phi = phi
        if success:
            cost = infos[agents[0]]["cost_m"]
            assert self.reward_sum + reward == pytest.approx(-cost, rel=1e-12, abs=TOL)
        else:
            assert reward == pytest.approx(-self.step_m, rel=1e-12, abs=TOL)
        self.reward_sum += reward
        if truncated:
            assert self.reward_sum == pytest.approx(-self.steps * self.step_m, rel=1e-9)

        self._check_observations(obs, agents)
        self.obs, self.infos = obs, infos
        if terminated or truncated:
            assert env.agents == [], "agents remain after the episode ended"
            COVERAGE["success" if success else "truncated"] += 1
            if truncated:
                COVERAGE["truncated_distance" if over else "truncated_cycles"] += 1
        else:
            assert env.agents == agents

    # ---- rules -------------------------------------------------------------------------

    @initialize(config=CONFIGS, seed=SEEDS)
    def make_env(self, config, seed):
        self._make(config)
        self._reset(seed=seed)

    # New worlds cost most of the run's time (an office takes tens of ms to generate), so
    # the rules that make them wait for the episode to end or to have run a while.
    @precondition(lambda self: not self.env.agents or self.steps >= 15)
    @rule(config=CONFIGS, seed=SEEDS)
    def make_another_env(self, config, seed):
        self._make(config)
        self._reset(seed=seed)

    @precondition(lambda self: not self.env.agents or self.steps >= 5)
    @rule(seed=SEEDS, how=st.sampled_from(["seed", "options", "none"]))
    def reset_env(self, seed, how):
        if how == "seed":
            self._reset(seed=seed)
        elif how == "options":
            self._reset(options={"world_seed": seed})
        else:
            self._reset()

    @precondition(lambda self: bool(self.env.agents))
    @rule(data=st.data())
    def step_legal(self, data):
        actions = {}
        for agent in self.env.agents:
            legal = np.flatnonzero(self.obs[agent]["action_mask"]).tolist()
            actions[agent] = data.draw(st.sampled_from(legal), label=agent)
        self._step(actions)

    @precondition(lambda self: bool(self.env.agents))
    @rule(data=st.data())
    def step_any(self, data):
        n = self.headings + 1
        kind = data.draw(st.sampled_from([int, np.int64, np.array]), label="type")
        actions = {a: kind(data.draw(st.integers(0, n - 1), label=a)) for a in self.env.agents}
        self._step(actions)

    def _drive(self, target: tuple[int, int], steps: int) -> None:
        """Oracle steps toward ``target`` along the true map's shortest paths."""
        env = self.env
        dist = grid.distance_field(env.world.occupancy == FREE, [target])
        for _ in range(steps):
            if not env.agents:
                break
            self._step(greedy_actions(env, dist))

    @precondition(lambda self: bool(self.env.agents))
    @rule(steps=st.integers(1, 60))
    def drive_to_goal(self, steps):
        self._drive(self.env.world.goal_cell, steps)

    @precondition(lambda self: bool(self.env.agents))
    @rule(steps=st.integers(1, 60), pick=st.integers(0, 2**16))
    def drive_near_goal(self, steps, pick):
        """Toward a free cell around the goal, so robots come near it from every side."""
        world = self.env.world
        rows, cols = np.nonzero(world.occupancy == FREE)
        goal_row, goal_col = world.goal_cell
        around = np.hypot(rows - goal_row, cols - goal_col) <= 2 * self.radius + 2
        cells = list(zip(rows[around].tolist(), cols[around].tolist(), strict=True))
        self._drive(cells[pick % len(cells)], steps)

    @precondition(lambda self: not self.env.agents)
    @rule()
    def step_after_done(self):
        env = self.env
        before = env.sim_state
        with pytest.raises(RuntimeError, match="reset"):
            env.step({a: 0 for a in env.possible_agents})
        assert env.sim_state is before and env.agents == []
        COVERAGE["step_after_done"] += 1

    @invariant()
    def state_is_in_its_space(self):
        if self.env is not None:
            assert self.env.state_space.contains(self.env.state())


REQUIRED = (
    "success",
    "truncated_cycles",
    "truncated_distance",
    "blocked",
    "near_but_blocked",
    "reset_mid_episode",
    "step_after_done",
    "camera",
    "world=office",
    "world=maze",
    "robots=1",
    "robots=2",
    "robots=3",
)


#: Outcomes too rare to require of the short default-tier run: with the constant pool
#: pinned it never brings a robot near the goal behind a wall (the long run does, 52 times).
RARE = ("near_but_blocked",)


@contextlib.contextmanager
def _no_local_constants() -> Iterator[None]:
    """Keep Hypothesis from drawing the constants of the loaded project modules.

    Hypothesis (6.131 and later, ``hypothesis.internal.conjecture.providers``) sometimes
    draws an integer or float from the literals of every non-test local module in
    ``sys.modules``. So a derandomized run's programs change when another test file
    imports one more module (a full ``pytest -n 2`` worker collects them all) or when a
    constant anywhere in the package changes, and a coverage count can then miss. With
    the pool empty, only Hypothesis's own constants are drawn. A Hypothesis without that
    pool is left as it is.
    """
    try:
        from hypothesis.internal.conjecture import providers
        from hypothesis.internal.constants_ast import Constants
    except ImportError:  # pragma: no cover - an older Hypothesis
        providers = None
    if not hasattr(providers, "_get_local_constants"):  # pragma: no cover
        yield
        return
    empty = Constants()
    providers.CONSTANTS_CACHE.cache.clear()
    try:
        with mock.patch.object(providers, "_get_local_constants", lambda: empty):
            yield
    finally:
        providers.CONSTANTS_CACHE.cache.clear()


def _run(config: settings, required: tuple[str, ...] = REQUIRED) -> None:
    COVERAGE.clear()
    with _no_local_constants():
        run_state_machine_as_test(EnvMachine, settings=config)
    missing = [k for k in required if not COVERAGE[k]]
    assert not missing, f"the run never reached {missing} (coverage {dict(COVERAGE)})"


def test_the_runs_draw_no_project_constants():
    providers = pytest.importorskip("hypothesis.internal.conjecture.providers")
    if not hasattr(providers, "_get_local_constants"):
        pytest.skip("this Hypothesis draws no local constants")
    import benchmarks.world_stats  # noqa: F401  (a module with many literals)

    assert 3100 in providers._get_local_constants().integers  # its range(2100, 3100)
    with _no_local_constants():
        assert not providers._get_local_constants().integers
    assert 3100 in providers._get_local_constants().integers


def test_env_state_machine():
    _run(FAST, tuple(k for k in REQUIRED if k not in RARE))


@pytest.mark.slow
def test_env_state_machine_long():
    _run(LONG)
