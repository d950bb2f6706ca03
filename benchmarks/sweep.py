r"""Sweep a planner's settings on training or validation maps (never the test maps).

Run::

    python -m benchmarks.sweep --world office --planner mrlsp --robots 3 \\
        --seeds 1500-1519 --param samples=5000,15000,50000 --param exploration=100,500 \\
        --baseline known_map --workers 2 --out benchmarks/results/sweeps/mrlsp_samples

Every combination of the ``--param`` values is one planner *variant*, named like
``mrlsp[samples=5000,exploration=100]`` and built by
``agents.registry.make_agent("mrlsp", samples=5000, exploration=100)``; each plays every
seed and team size. Parameter names are checked against the planner's ``__init__``
signature; values are read as Python literals (``5000``, ``0.5``, ``True``), else kept
as strings. Seeds 2000-2099 are the test maps and are refused: tune on 1000-1999.

The episodes go through the leaderboard runner (:func:`benchmarks.run.run_benchmark`),
so the folder has the same resumable ``results.jsonl`` and ``config.json`` (rerun the
command to finish an interrupted sweep; a wider grid in the same folder runs only the
new variants), the same backends (``--backend ray``) and the leaderboard files. On top,
``sweep.md`` has one row per setting: success rate, mean cost on successes, mean cost
counting failures and, with ``--baseline``, the ratio of cost to the baseline's on the
seeds where both succeeded; ``sweep.png`` plots mean cost on successes (95% CI) against
the first ``--param``, one line per value of the others (and team size). As the runner,
it writes into ``benchmarks/results/`` only from a clean git tree or with ``--allow-dirty``
(:mod:`benchmarks.provenance`).
"""

from __future__ import annotations

import argparse
import ast
import functools
import inspect
import itertools
import json
import logging
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks import plots, provenance, report, stats
from benchmarks import run as bench
from benchmarks.records import CONFIG_FILE, RESULTS_FILE, load_results
from mrlsp_env.backends import add_backend_arguments
from mrlsp_env.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from mrlsp_env.seeds import parse_seeds, refuse_test_seeds

log = logging.getLogger("benchmarks.sweep")

SWEEP_FILE = "sweep.json"


@dataclass(frozen=True)
class SweepSettings:
    """Settings of one sweep (the command-line arguments).

    Attributes:
        world: World kind (``office`` or ``maze``).
        planner: Registered planner name whose settings are swept.
        params: Parameter name -> values to try, in the order given (the first is the
            x axis of ``sweep.png``).
        robots: Team sizes.
        seeds: Training/validation seeds, as ranges and lists (``1500-1519``).
        baseline: A registered planner to compare with (``known_map``), or ``None``.
        out: Results folder.
        workers: Worker processes (0: in this process).
        backend: ``local`` or ``ray``.
        address: Ray address with ``backend="ray"``.
        small: Play the small test-size worlds.
        max_cycles: Step limit of every episode (the env's default when ``None``).
        progress: Show a progress bar on terminals.
        allow_dirty: Write into ``benchmarks/results/`` from a dirty git tree, recording
            a SHA-256 of ``git diff HEAD`` (:func:`benchmarks.provenance.check_clean`).
    """

    world: str
    planner: str
    params: Mapping[str, tuple[Any, ...]]
    robots: tuple[int, ...] = (1,)
    seeds: str = "1500-1519"
    baseline: str | None = None
    out: Path = Path("benchmarks/results/sweeps/sweep")
    workers: int = 2
    backend: str = "local"
    address: str | None = None
    small: bool = False
    max_cycles: int | None = None
    progress: bool = True
    allow_dirty: bool = False


def parse_value(text: str) -> Any:
    """A parameter value: a Python literal (``5000``, ``0.5``, ``True``) or the string."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _split_values(text: str) -> list[str]:
    """Split ``text`` at the commas outside brackets and quotes.

    ``"('a.pt','b.pt'),office"`` gives ``["('a.pt','b.pt')", "office"]``, so a value may be
    a tuple or list literal (an ensemble's ``weights``).
    """
    parts, depth, quote, start = [], 0, "", 0
    for k, char in enumerate(text):
        if quote:
            quote = "" if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(text[start:k])
            start = k + 1
    parts.append(text[start:])
    return parts


def parse_params(specs: Sequence[str]) -> dict[str, tuple[Any, ...]]:
    """Parse ``["samples=5000,15000", "exploration=100"]`` into name -> values.

    Raises:
        ValueError: A spec without ``=`` or values, a name given twice, or a value
            given twice.
    """
    params: dict[str, tuple[Any, ...]] = {}
    for spec in specs:
        name, sep, values = spec.partition("=")
        name = name.strip()
        parts = [v.strip() for v in _split_values(values)] if sep else []
        if not name or not parts or any(not v for v in parts):
            raise ValueError(
                f"--param {spec!r} is not NAME=VALUE[,VALUE...], e.g. samples=5000,15000"
            )
        if name in params:
            raise ValueError(f"--param {name} is given twice; give all its values at once")
        parsed = tuple(parse_value(v) for v in parts)
        if len(set(map(repr, parsed))) != len(parsed):
            raise ValueError(f"--param {spec!r} names a value twice")
        params[name] = parsed
    if not params:
        raise ValueError("give at least one --param NAME=VALUE[,VALUE...]")
    return params


def planner_parameters(factory: Callable[..., Any]) -> list[str]:
    """The keyword parameters of a planner factory (its ``__init__`` for a class)."""
    signature = inspect.signature(factory)
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return [p.name for p in signature.parameters.values() if p.kind in kinds]


def check_seeds(seeds: str) -> list[int]:
    """The seeds of ``seeds``; raise ``ValueError`` if any is a test map (2000-2099)."""
    return refuse_test_seeds(
        parse_seeds(seeds),
        "seeds",
        "tune on training or validation maps such as 1000-1499 or 1500-1599",
    )


def variant_name(planner: str, kwargs: Mapping[str, Any]) -> str:
    """``planner[k1=v1,k2=v2]``: the name a variant is recorded under (strings quoted)."""
    text = [f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}" for k, v in kwargs.items()]
    return f"{planner}[{','.join(text)}]"


def variants(
    planner: str, params: Mapping[str, Sequence[Any]], registry: Mapping[str, Callable[..., Any]]
) -> dict[str, functools.partial]:
    """Name -> picklable factory of every combination of ``params``, checked.

    Raises:
        ValueError: An unknown planner, a parameter its ``__init__`` does not take
            (the message lists the ones it takes), or a value its ``__init__`` refuses.
    """
    from agents.registry import make_agent

    if planner not in registry:
        raise ValueError(f"unknown planner {planner!r}; allowed: {sorted(registry)}")
    allowed = planner_parameters(registry[planner])
    unknown = [name for name in params if name not in allowed]
    if unknown:
        raise ValueError(
            f"planner {planner!r} takes no parameter {unknown}; allowed: {sorted(allowed)}"
        )
    out = {}
    names = list(params)
    for values in itertools.product(*(params[n] for n in names)):
        kwargs = dict(zip(names, values, strict=True))
        factory = functools.partial(make_agent, planner, **kwargs)
        name = variant_name(planner, kwargs)
        try:
            factory()  # construction checks the values; the planner is built again per episode
        except (TypeError, ValueError) as err:
            raise ValueError(f"{name}: {err}") from err
        out[name] = factory
    return out


# ---- report ---------------------------------------------------------------------------


def _baseline_ratio(
    records: Sequence[Mapping[str, Any]], world: str, planner: str, baseline: str, robots: int
) -> float:
    """Total cost over the baseline's total on the seeds where both succeeded."""

    def costs(name: str) -> dict[int, float]:
        return {
            int(r["seed"]): float(r["cost_m"])
            for r in records
            if (r["world"], r["planner"], int(r["robots"])) == (world, name, robots)
            and r["success"]
            and r["cost_m"] is not None
            and r["error"] is None
        }

    ours, base = costs(planner), costs(baseline)
    shared = sorted(set(ours) & set(base))
    total = math.fsum(base[s] for s in shared)
    return math.fsum(ours[s] for s in shared) / total if shared and total > 0 else math.nan


def sweep_markdown(
    settings: SweepSettings,
    cells: Mapping[tuple[str, str, int], stats.CellStats],
    records: Sequence[Mapping[str, Any]],
    names: Mapping[str, Mapping[str, Any]],
) -> str:
    """``sweep.md``: one row per (setting, team size)."""
    header = [
        "setting",
        "robots",
        "episodes",
        "success rate",
        "mean cost on successes [m] (95% CI)",
        "mean cost counting failures [m] (95% CI)",
    ]
    if settings.baseline:
        header.append(f"cost ratio to {settings.baseline}")
    rows = []
    rows_of = [*names, *([settings.baseline] if settings.baseline else [])]
    for robots in settings.robots:
        for name in rows_of:
            c = cells.get((settings.world, name, robots))
            if c is None:
                continue
            row = [
                name.replace("|", "\\|"),
                str(robots),
                str(c.episodes),
                report.success_text(c),
                report.mean_text(c.mean_cost_m, c.se_cost_m, c.ci_low_m, c.ci_high_m),
                report.mean_text(c.mean_all_m, c.se_all_m, c.ci_all_low_m, c.ci_all_high_m),
            ]
            if settings.baseline:
                ratio = _baseline_ratio(records, settings.world, name, settings.baseline, robots)
                row.append(report.fmt(ratio, 3))
            rows.append(row)
    lines = [
        f"# Sweep of {settings.planner} on {settings.world}",
        "",
        f"Parameters: `{json.dumps({k: list(v) for k, v in settings.params.items()})}`;"
        f" seeds `{settings.seeds}`; team sizes {list(settings.robots)}"
        + ("; small worlds" if settings.small else "")
        + ".",
        "",
        "Mean cost on successes leaves failed episodes out (they count in the success rate);"
        " mean cost counting failures charges a failed episode the cost elapsed when it"
        " ended. The ratio divides the total cost by the baseline's on the seeds where both"
        " succeeded.",
        "",
        *report.md_table(header, rows),
        "",
        "Plot: [sweep.png](sweep.png)",
    ]
    return "\n".join(lines) + "\n"


def sweep_png(
    settings: SweepSettings,
    cells: Mapping[tuple[str, str, int], stats.CellStats],
    names: Mapping[str, Mapping[str, Any]],
) -> bytes:
    """Mean cost vs the first parameter, one line per value of the others and team size."""
    first, *others = list(settings.params)
    xs = settings.params[first]
    numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs)
    position = {repr(x): (float(x) if numeric else float(i)) for i, x in enumerate(xs)}
    lines: dict[str, list[tuple[float, stats.CellStats]]] = {}
    for robots in settings.robots:
        for name, kwargs in names.items():
            rest = ", ".join(f"{k}={kwargs[k]}" for k in others)
            team = report.robots_label(robots)
            label = ", ".join(filter(None, [settings.planner, rest, team]))
            cell = cells.get((settings.world, name, robots))
            if cell is not None:
                lines.setdefault(label, []).append((position[repr(kwargs[first])], cell))
        if settings.baseline:
            cell = cells.get((settings.world, settings.baseline, robots))
            if cell is not None:
                label = f"{settings.baseline}, {report.robots_label(robots)}"
                lines[label] = [(position[repr(x)], cell) for x in xs]
    dashed = [k for k in lines if settings.baseline and k.startswith(f"{settings.baseline}, ")]
    positive = numeric and all(float(x) > 0 for x in xs)
    log_x = positive and max(map(float, xs)) / min(map(float, xs)) >= 10
    png = plots.errorbar_plot(
        lines,
        first,
        f"{settings.planner} on {settings.world}: mean cost vs {first}",
        dashed=dashed,
        xticks=[position[repr(x)] for x in xs],
        log_x=log_x,
    )
    return png


# ---- the sweep ------------------------------------------------------------------------


def run_sweep(settings: SweepSettings, command: str | None = None) -> Path:
    """Run (or resume) a sweep and write ``sweep.md``, ``sweep.png`` and the leaderboard.

    Returns:
        The results folder.

    Raises:
        ValueError: Test seeds, unknown planner or parameter names, refused values,
            bad backend settings, or a folder of other run settings.
        RuntimeError: ``backend="ray"`` without Ray installed.
    """
    from agents.registry import DIAGNOSTICS, PLANNERS, make_agent

    check_seeds(settings.seeds)
    factories = variants(settings.planner, settings.params, {**PLANNERS, **DIAGNOSTICS})
    names = {
        name: dict(zip(settings.params, values, strict=True))
        for name, values in zip(
            factories, itertools.product(*settings.params.values()), strict=True
        )
    }
    planners: dict[str, Any] = dict(factories)
    if settings.baseline is not None:
        if settings.baseline not in PLANNERS:
            raise ValueError(f"unknown baseline {settings.baseline!r}; allowed: {sorted(PLANNERS)}")
        planners[settings.baseline] = functools.partial(make_agent, settings.baseline)
    run_settings = bench.Settings(
        worlds=(settings.world,),
        planners=tuple(planners),
        robots=tuple(settings.robots),
        seeds=settings.seeds,
        workers=settings.workers,
        backend=settings.backend,
        address=settings.address,
        out=Path(settings.out),
        max_cycles=settings.max_cycles,
        small=settings.small,
        progress=settings.progress,
        allow_dirty=settings.allow_dirty,
    )
    out = bench.run_benchmark(run_settings, planners=planners, command=command)
    records = [
        r
        for r in load_results(out / RESULTS_FILE)
        if r["world"] == settings.world and r["planner"] in planners
    ]
    config = json.loads((out / CONFIG_FILE).read_text(encoding="utf-8"))
    cells = stats.cell_stats(records, config)
    atomic_write_text(out / "sweep.md", sweep_markdown(settings, cells, records, names))
    atomic_write_bytes(out / "sweep.png", sweep_png(settings, cells, names))
    atomic_write_json(
        out / SWEEP_FILE,
        {
            "world": settings.world,
            "planner": settings.planner,
            "params": {k: list(v) for k, v in settings.params.items()},
            "robots": list(settings.robots),
            "seeds": settings.seeds,
            "baseline": settings.baseline,
            "variants": list(names),
        },
    )
    return out


def build_parser() -> argparse.ArgumentParser:
    """The argument parser."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.sweep", description=__doc__.split("\n")[0], allow_abbrev=False
    )
    parser.add_argument("--world", choices=sorted(bench.WORLDS), required=True)
    parser.add_argument("--planner", required=True, help="registered planner to sweep")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="a planner __init__ argument and its values; repeat for a grid",
    )
    parser.add_argument("--robots", nargs="+", type=int, default=[1], help="team sizes")
    parser.add_argument(
        "--seeds", default="1500-1519", help="training/validation seeds (not 2000-2099)"
    )
    parser.add_argument("--baseline", default=None, help="planner to compare with (known_map)")
    parser.add_argument("--out", type=Path, required=True, help="results folder")
    add_backend_arguments(parser)
    parser.add_argument("--small", action="store_true", help="small test-size worlds")
    parser.add_argument("--max-cycles", type=int, default=None, help="step limit per episode")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    provenance.add_allow_dirty_argument(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit code (130 after Ctrl-C)."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    parser = build_parser()
    args = parser.parse_args(argv)
    command = "python -m benchmarks.sweep" + "".join(
        f" {a}" for a in (sys.argv[1:] if argv is None else argv)
    )
    try:
        settings = SweepSettings(
            world=args.world,
            planner=args.planner,
            params=parse_params(args.param),
            robots=tuple(args.robots),
            seeds=args.seeds,
            baseline=args.baseline,
            out=args.out,
            workers=args.workers,
            backend=args.backend,
            address=args.address,
            small=args.small,
            max_cycles=args.max_cycles,
            progress=not args.no_progress,
            allow_dirty=args.allow_dirty,
        )
        out = run_sweep(settings, command=command)
    except (ValueError, RuntimeError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    except KeyboardInterrupt:
        sys.stderr.write(bench.interrupted_message(args.out))
        return 130
    sys.stdout.write((out / "sweep.md").read_text(encoding="utf-8"))
    return 0


if __name__ == "__main__":
    # Run the importable module's main, not this __main__ copy: Ray pickles functions
    # and classes of __main__ by value (with their module's globals), which fails.
    from benchmarks.sweep import main as _main

    raise SystemExit(_main())
