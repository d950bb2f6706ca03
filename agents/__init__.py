"""Planner agents for mrlsp-env (DESIGN.md section 6).

Every planner follows the :class:`~agents.protocol.Agent` protocol; build one by name::

    agent = make_agent("optimistic")
    agent.reset(TaskInfo.from_env(env), world=env.world if agent.uses_true_world else None)
    actions = agent.act(observations)

Planners: ``known_map`` (:class:`KnownMapAgent`, the oracle lower bound), ``optimistic``
(:class:`OptimisticAgent`, the non-learned LSA baseline), ``nearest_frontier``
(:class:`NearestFrontierAgent`, Yamauchi 1997) and ``lsa_lsp`` (:class:`LSALSPAgent`,
learned subgoal properties with LSP costs and linear sum assignment; LSP with one robot)
and ``mrlsp`` (:class:`MRLSPAgent`, the paper's planner: PO-UCT over joint assignments;
``mrlsp_100k`` is the same planner with 100,000 samples per step), and ``rl``
(:class:`agents.rl.RLAgent`, the reinforcement-learning baseline). Later planners join
with :func:`register_planner`.

Structure (composition, not inheritance): every planner but the oracle and ``rl`` is one
:class:`~agents.frontier_agent.FrontierAgent` configured by an *assignment rule*
(:mod:`agents.assignment` holds the one linear-sum-assignment helper). The learned
planners' rule is :class:`agents.learned.LearnedRule` (estimator, LSP step, commitment,
watchdog from :mod:`agents.commitment`) with a *choice*: LSA-LSP's
:class:`~agents.learned.LSPChoice` or MR-LSP's :class:`~agents.mrlsp.MRLSPChoice`. The
navigation layer (:mod:`agents.navigation`) drives every one of them. Planners see only
observations and :class:`TaskInfo` (from the env's public ``task_spec``); the known-map
oracle alone gets the true world. Nothing here imports :mod:`benchmarks`.
"""

from agents.known_map import KnownMapAgent
from agents.lsa_lsp import LSALSPAgent
from agents.mrlsp import MRLSPAgent
from agents.navigation import Navigator, Target
from agents.nearest_frontier import NearestFrontierAgent
from agents.optimistic import OptimisticAgent
from agents.protocol import Agent, TaskInfo
from agents.registry import DIAGNOSTICS, PLANNERS, make_agent, register_planner

__all__ = [
    "DIAGNOSTICS",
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
