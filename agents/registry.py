"""Planner registry: build any planner by name (the benchmark runner's entry point).

Example:
    >>> from agents import make_agent
    >>> make_agent("optimistic").name
    'optimistic'
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from agents.known_map import KnownMapAgent
from agents.lsa_lsp import LSALSPAgent
from agents.mrlsp import MRLSPAgent
from agents.nearest_frontier import NearestFrontierAgent
from agents.optimistic import OptimisticAgent
from agents.property_oracle import PropertyOracleAgent
from agents.protocol import Agent
from agents.rl.agent import RLAgent
from agents.rl.subgoal import SubgoalAgent

__all__ = ["DIAGNOSTICS", "PLANNERS", "make_agent", "register_planner"]

#: Factories of the registered planners, by name; ``factory(**kwargs)`` builds one. A
#: variant of a planner is an entry with other settings, not a class: ``mrlsp_100k`` is
#: MR-LSP with 100,000 PO-UCT samples per step (the paper's remedy for its 3-robot
#: office run).
PLANNERS: dict[str, Callable[..., Agent]] = {
    "known_map": KnownMapAgent,
    "optimistic": OptimisticAgent,
    "nearest_frontier": NearestFrontierAgent,
    "lsa_lsp": LSALSPAgent,
    "mrlsp": MRLSPAgent,
    "mrlsp_100k": functools.partial(MRLSPAgent, samples=100_000),
    "rl": RLAgent,
    "rl_subgoal": SubgoalAgent,
}

#: Diagnostics, by name: built by :func:`make_agent` and swept by ``benchmarks.sweep``,
#: but not leaderboard planners (the runner plays :data:`PLANNERS`). ``lsa_lsp_oracle``
#: and ``mrlsp_oracle`` are those planners fed subgoal properties from the true map
#: (:mod:`agents.property_oracle`).
DIAGNOSTICS: dict[str, Callable[..., Agent]] = {
    "lsa_lsp_oracle": functools.partial(PropertyOracleAgent, "lsa_lsp"),
    "mrlsp_oracle": functools.partial(PropertyOracleAgent, "mrlsp"),
}


def register_planner(name: str, factory: Callable[..., Agent], *, replace: bool = False) -> None:
    """Add a planner to :data:`PLANNERS`.

    Args:
        name: Registry name (what :func:`make_agent` takes).
        factory: Callable that builds the agent from keyword arguments.
        replace: Allow replacing a planner already registered under ``name``.

    Raises:
        TypeError: ``name`` is not a string or ``factory`` is not callable.
        ValueError: ``name`` is empty or taken and ``replace`` is False.
    """
    if not isinstance(name, str) or not name:
        raise (TypeError if not isinstance(name, str) else ValueError)(
            f"planner name must be a non-empty string, got {name!r}"
        )
    if not callable(factory):
        raise TypeError(f"factory for planner {name!r} must be callable, got {factory!r}")
    if name in PLANNERS and not replace:
        raise ValueError(f"planner {name!r} is already registered; pass replace=True to replace it")
    PLANNERS[name] = factory


def make_agent(name: str, **kwargs: Any) -> Agent:
    """Build the planner registered as ``name`` with ``kwargs``.

    Raises:
        ValueError: no planner or diagnostic is registered as ``name``; the message
            lists the registered ones.
    """
    try:
        factory = PLANNERS[name] if name in PLANNERS else DIAGNOSTICS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown planner {name!r}; registered planners: {sorted(PLANNERS)}; "
            f"diagnostics: {sorted(DIAGNOSTICS)}"
        ) from None
    return factory(**kwargs)
