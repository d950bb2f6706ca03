"""Detect another distribution's ``agents`` or ``benchmarks`` package shadowing ours.

mrlsp-env installs three top-level packages: ``mrlsp_env``, ``agents`` (the planners) and
``benchmarks`` (the runner). Other distributions use those names too: the OpenAI Agents
SDK imports as ``agents``, and TorchRL's wheel carries a ``benchmarks`` folder. Where one of
them is found first on ``sys.path``, ``import agents.registry`` would fail deep inside
with a confusing ``ModuleNotFoundError``, or run someone else's code. :func:`check` runs
when ``mrlsp_env`` is imported: it finds (without importing) where each name resolves
and raises an ``ImportError`` naming both packages if it is not mrlsp-env's own.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

#: Top-level packages mrlsp-env installs beside ``mrlsp_env``.
SIBLINGS = ("agents", "benchmarks")


def _distributions(name: str) -> list[str]:
    from importlib import metadata

    return sorted(set(metadata.packages_distributions().get(name, [])))


def check(root: Path | None = None) -> None:
    """Raise ``ImportError`` if ``agents`` or ``benchmarks`` resolves outside mrlsp-env.

    Args:
        root: The folder that holds mrlsp-env's packages (default: the one holding
            ``mrlsp_env``).
    """
    root = Path(__file__).resolve().parents[1] if root is None else Path(root).resolve()
    for name in SIBLINGS:
        ours = root / name
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        if spec is None:
            continue  # not installed here (e.g. a partial source tree): nothing shadows it
        found = [Path(p).resolve() for p in (spec.submodule_search_locations or [])]
        if spec.origin not in (None, "namespace"):
            found = [Path(spec.origin).resolve().parent]
        if ours in found:
            continue
        others = [d for d in _distributions(name) if d.lower().replace("_", "-") != "mrlsp-env"]
        where = ", ".join(str(p) for p in found) or str(spec.origin)
        owner = f" (installed by {', '.join(others)})" if others else ""
        raise ImportError(
            f"the top-level package {name!r} resolves to {where}{owner}, not to mrlsp-env's "
            f"{ours}. Both install a package named {name!r}, and only one can be imported: "
            f"use separate virtual environments, or uninstall the other distribution."
        )
