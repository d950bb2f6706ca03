"""Planner agents for mrlsp-env (DESIGN.md section 6).

Every planner follows the :class:`~agents.protocol.Agent` protocol; build one by name::

    agent = make_agent("optimistic")
    agent.reset(TaskInfo.from_env(env), world=env.world if agent.uses_true_world else None)
    actions = agent.act(observations)

Planners: ``known_map`` (:class:`KnownMapAgent`, the oracle lower bound), ``optimistic``
(:class:`OptimisticAgent`, the non-learned LSA baseline), ``nearest_frontier``
(:class:`NearestFrontierAgent`, Yamauchi 1997) and ``lsa_lsp`` (:class:`LSALSPAgent`,
learned subgoal properties with LSP costs and linear sum assignment; LSP with one robot)
and ``mrlsp`` (:class:`MRLSPAgent`, the paper's planner: PO-UCT over joint assignments).
Later planners join with :func:`register_planner`.
"""

from agents.known_map import KnownMapAgent
from agents.lsa_lsp import LSALSPAgent
from agents.mrlsp import MRLSPAgent
from agents.navigation import Navigator, Target
from agents.nearest_frontier import NearestFrontierAgent
from agents.optimistic import OptimisticAgent
from agents.protocol import Agent, TaskInfo
from agents.registry import PLANNERS, make_agent, register_planner

__all__ = [
    "PLANNERS",
    "Agent",
    "KnownMapAgent",
    "LSALSPAgent",
    "MRLSPAgent",
    "NearestFrontierAgent",
    "Navigator",
    "OptimisticAgent",
    "Target",
    "TaskInfo",
    "make_agent",
    "register_planner",
]
