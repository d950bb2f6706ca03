"""The reinforcement-learning baseline (Stable-Baselines3; install the ``rl`` extra).

- :mod:`agents.rl.observations`: each robot's learning observation (map crop, shrunk
  panorama, goal and teammates relative to the robot) and its config;
- :mod:`agents.rl.wrappers`: the same as PettingZoo / Gymnasium wrappers;
- :mod:`agents.rl.vec_env`: :class:`MultiRobotVecEnv`, parameter sharing over robots as
  an SB3 ``VecEnv`` with truncation flags, seeding and action masks;
- :mod:`agents.rl.policy`: the features extractor and weights-only policy files;
- :mod:`agents.rl.settings`: :class:`~agents.rl.settings.TrainArgs`, the run's settings;
- :mod:`agents.rl.train`: ``python -m agents.rl.train`` (PPO / ``MaskablePPO``), with
  :mod:`agents.rl.monitor` (the training callback, learning curves) and
  :mod:`agents.rl.evaluation` (greedy evaluation on validation maps);
- :mod:`agents.rl.agent`: :class:`RLAgent`, registered as the planner ``rl``.

Only :mod:`agents.rl.observations`, :mod:`agents.rl.wrappers` and :mod:`agents.rl.agent`
import without the ``rl`` extra.
"""

from agents.rl.agent import RLAgent
from agents.rl.observations import ObservationConfig, RobotView

__all__ = ["ObservationConfig", "RLAgent", "RobotView"]
