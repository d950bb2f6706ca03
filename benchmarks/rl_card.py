"""Write the card of the shipped RL policies: ``python -m benchmarks.rl_card``.

Reads the metadata stored in ``agents/rl/weights/{office,maze}.pt`` (command, budget,
wall time, validation results), the learning curves next to them, and the ``rl`` rows of
the committed leaderboard (``benchmarks/results/leaderboard/results.jsonl``) when they
are there, and writes ``agents/rl/weights/README.md``, with ``NOTES.md`` (hand-written:
what the numbers mean, what more budget would likely buy) appended. Everything else in
the card comes from those files, so it always matches the weights.

The card lives on the benchmark side because its test-map table uses the leaderboard's
statistics (:func:`benchmarks.stats.cell_stats`): agents import nothing from benchmarks.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.rl.agent import WEIGHTS_DIR
from benchmarks import RESULTS_DIR
from benchmarks.stats import cell_stats
from mrlsp_env.io import atomic_write_text

__all__ = ["main", "policy_card"]

DEFAULT_LEADERBOARD = RESULTS_DIR / "leaderboard"  # relative to the working directory


def _fmt(value: Any, digits: int = 1) -> str:
    if value is None or value != value:  # None or NaN
        return "-"
    return f"{value:.{digits}f}"


def _leaderboard_rows(world: str, folder: Path, planner: str = "rl") -> list[str]:
    path = folder / "results.jsonl"
    if not path.exists():
        return ["No leaderboard records yet."]
    records = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line]
    config_path = folder / "config.json"
    config = json.loads(config_path.read_text(encoding="utf-8")) if config_path.exists() else None
    shown = (planner, "optimistic", "mrlsp") if planner == "rl_subgoal" else (planner, "optimistic")
    chosen = [r for r in records if r["world"] == world and r["planner"] in shown]
    if not any(r["planner"] == planner for r in chosen):
        return [f"No `{planner}` episodes in the committed leaderboard yet."]
    stats = cell_stats(chosen, config)
    lines = [
        "| planner | robots | episodes | success | mean cost on successes [m] "
        "| mean cost counting failures [m] |",
        "|---|---|---|---|---|---|",
    ]
    for (_, planner, robots), c in sorted(stats.items(), key=lambda kv: (kv[0][2], kv[0][1])):
        lines.append(
            f"| {planner} | {robots} | {c.episodes} | {c.success_rate:.0%} | "
            f"{_fmt(c.mean_cost_m)} | {_fmt(c.mean_all_m)} |"
        )
    return lines


def _world_section(world: str, path: Path, leaderboard: Path, planner: str = "rl") -> list[str]:
    from agents.rl.policy import load_policy
    from agents.rl.subgoal import load_subgoal_policy

    if planner == "rl_subgoal":
        file: Any = load_subgoal_policy(path)
        observation, version = file.config.to_json(), _world_version(path)
    else:
        file = load_policy(path)
        observation, version = file.observation.to_json(), file.world_version
    meta = file.metadata
    params = sum(p.numel() for p in file.policy.parameters())
    hyper = meta.get("hyperparameters", {})
    lines = [
        f"## {world}: `{planner}`",
        "",
        f"- File: `{path.name}` ({path.stat().st_size / 1e6:.2f} MB), weights SHA-256 "
        f"`{file.sha256[:16]}...`; {params:,} parameters; algorithm `{meta.get('algo')}`.",
        f"- Command: `{meta.get('command')}`",
        f"- Budget: {meta.get('timesteps', 0):,} environment steps (robot slots), "
        f"{_fmt(meta.get('wall_minutes'))} min wall time on the 2-core development VM "
        "(1 torch thread, 1 env worker; what else ran on the machine: notes below).",
        f"- Training maps: seeds {meta.get('train_seeds')} of {world} generator "
        f"{version}; team sizes "
        f"{meta.get('robots')} (one env copy each, parameter sharing); episodes cut at "
        f"{meta.get('max_cycles')} steps; shaping coefficient {meta.get('shaping_coef')}.",
        f"- Hyperparameters: {', '.join(f'{k} {v}' for k, v in hyper.items())}.",
        f"- Observation: `{observation}`.",
        f"- Learning curves: [`{path.stem}.curves.png`]({path.stem}.curves.png)",
    ]
    selection = meta.get("selection")
    if selection:
        lines.append(
            f"- Checkpoint chosen on validation maps {selection['seeds']} (greedy, every team "
            f"size, cut at {selection['max_cycles']} steps) among "
            f"{len(selection['history'])} checkpoints: the one at "
            f"{selection['chosen_timesteps']:,} steps (success "
            f"{selection['chosen_success_rate']:.0%})."
        )
    lines.append("")
    validation = meta.get("validation")
    if validation:
        lines += [
            f"Validation (maps {validation['seeds']}, greedy, cut at "
            f"{validation['max_cycles']} steps):",
            "",
            "| robots | episodes | success | mean cost on successes [m] "
            "| mean cost counting failures [m] |",
            "|---|---|---|---|---|",
        ]
        for n, row in sorted(validation["by_robots"].items()):
            lines.append(
                f"| {n} | {row['episodes']} | {row['success_rate']:.0%} | "
                f"{_fmt(row['mean_cost_m'])} | {_fmt(row['mean_elapsed_m'])} |"
            )
        lines.append("")
    lines += [
        f"Test maps 2000-2099 (`{_shown(leaderboard)}`, 2500-step / 4000-cell limits), "
        "with the reference planners that folder holds (optimistic; MR-LSP beside "
        "`rl_subgoal`):",
        "",
        *_leaderboard_rows(world, leaderboard, planner),
        "",
    ]
    return lines


def _shown(folder: Path) -> str:
    """The results folder as the card names it (relative to the repository when inside)."""
    parts = Path(folder).resolve().parts
    if "benchmarks" in parts:
        return "/".join(parts[parts.index("benchmarks") :])
    return str(folder)


def _world_version(path: Path) -> Any:
    from agents.rl.subgoal import FORMAT, VERSION
    from agents.weights_file import read_weights_file

    return read_weights_file(path, FORMAT, VERSION).get("world_version")


def policy_card(weights_dir: Path = WEIGHTS_DIR, leaderboard: Path = DEFAULT_LEADERBOARD) -> str:
    """The card's Markdown text."""
    lines = [
        "# Shipped RL policies",
        "",
        "Generated by `python -m benchmarks.rl_card` from the policy files; do not edit by hand "
        "(edit `NOTES.md`).",
        "",
        "Each file is a weights-only policy (`torch.load(weights_only=True)`, checksummed). "
        "`WORLD.pt` is what `agents.rl.RLAgent` (the `rl` planner) loads for its world: one "
        "policy drives every robot on its own egocentric view (see "
        "`agents/rl/observations.py`) and takes the most likely legal move. "
        "`WORLD_subgoal.pt` is what `agents.rl.subgoal.SubgoalAgent` (`rl_subgoal`) loads: "
        "one policy chooses every robot's frontier among its top candidates (see "
        "`agents/rl/subgoal.py`), greedily, and the navigation layer drives there.",
        "",
    ]
    for world in ("office", "maze"):
        for planner, name in (("rl", f"{world}.pt"), ("rl_subgoal", f"{world}_subgoal.pt")):
            path = weights_dir / name
            if path.exists():
                lines += _world_section(world, path, leaderboard, planner)
    notes = weights_dir / "NOTES.md"
    if notes.exists():
        lines += [notes.read_text(encoding="utf-8").rstrip(), ""]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--weights", type=Path, default=WEIGHTS_DIR)
    parser.add_argument("--leaderboard", type=Path, default=DEFAULT_LEADERBOARD)
    args = parser.parse_args(argv)
    path = atomic_write_text(
        args.weights / "README.md", policy_card(args.weights, args.leaderboard)
    )
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
