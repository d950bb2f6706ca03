"""The soak benchmark's report: ``soak.md`` and ``soak.json`` (:mod:`benchmarks.soak`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mrlsp_env.io import atomic_write_json, atomic_write_text

JSON_NAME = "soak.json"
MD_NAME = "soak.md"


def _num(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:,.{digits}f}"


def _change(start: float | None, end: float | None) -> str:
    """``"342.0 -> 353.2 (+11.2)"`` [MB], or ``"-"`` without readings."""
    if start is None or end is None:
        return "-"
    return f"{start:.1f} -> {end:.1f} ({end - start:+.1f})"


def markdown(result: Mapping[str, Any]) -> str:
    """The results page."""
    mem = result["memory"]
    lines = [
        "# Soak: many episodes in one process",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']}  ",
    ]
    totals = result.get("totals")
    if totals:
        lines.append(f"Wall time: {totals['wall_s']:,.0f} s (warm-up {mem['warmup_s']:.1f} s)")
    else:
        lines.append(
            "Wall time: not finished (a phase still `running` below is one the process died in)"
        )
    lines += [
        "",
        "Everything runs in one process; an exception ends its episode, not the soak. RSS"
        f" ({mem['source']}) is read after `gc.collect()` at each phase boundary, and again"
        ' after `malloc_trim(0)` ("in use": without the free memory that the C heap keeps,'
        " tens of MB that come and go between episodes)"
        + ("" if mem["malloc_trim"] else " where the C library has it (not here)")
        + ". Growth counts from the baseline, after a warm-up of short episodes (imports,"
        " the networks' weights, first allocations).",
        "",
    ]
    if totals:
        verdict = "PASSED" if totals["passed"] else "FAILED"
        lines += [
            f"**Acceptance {verdict}**: {totals['crashes']} crashes and"
            f" {totals['unexpected_exceptions']} unexpected exceptions in"
            f" {totals['episodes']:,} episodes ({totals['steps']:,} steps);"
            f" memory growth {mem['growth_mb']:+.1f} MB"
            + (" in use" if mem["trimmed_growth_mb"] is not None else "")
            + f" ({'under' if mem['passed'] else 'NOT under'} {mem['limit_mb']:g} MB).",
            "",
            f"Memory: {mem['before_warmup_mb']:.1f} MB before the warm-up; RSS"
            f" {_change(mem['baseline_mb'], mem['end_mb'])} MB, in use"
            f" {_change(mem['baseline_trimmed_mb'], mem['end_trimmed_mb'])} MB from the"
            f" baseline to the end; peak RSS {mem['peak_mb']:.1f} MB. Python warnings:"
            f" {totals['warnings']} (each distinct one once per place).",
            "",
        ]
    for name, p in result["phases"].items():
        lines += [f"## {p['title']} (`{name}`)", ""]
        lines.append(
            f"Seeds {p['seeds']}, at most {p['max_cycles']} steps per episode, camera:"
            f" {p['camera']}"
            + (f", planners {', '.join(p['planners'])} in turn" if p["planners"] else "")
            + "."
        )
        lines.append("")
        if p["status"] != "done":
            lines += [
                f"**Status: {p['status']}** ({p['episodes_planned']:,} episodes planned, RSS"
                f" {p['rss_start_mb']:.1f} MB at the start).",
                "",
            ]
            continue
        lines += [
            "| episodes | steps | successes | crashes | unexpected exceptions | warnings |"
            " episodes/s | steps/s | wall [s] | RSS [MB] | in use [MB] |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
            f"| {p['episodes']:,} | {p['steps']:,} | {p['successes']:,} | {p['crashes']} |"
            f" {p['unexpected_exceptions']} | {p['warnings']} | {_num(p['episodes_per_s'], 2)} |"
            f" {_num(p['steps_per_s'], 0)} | {_num(p['wall_s'])} |"
            f" {_change(p['rss_start_mb'], p['rss_end_mb'])} |"
            f" {_change(p['trimmed_start_mb'], p['trimmed_end_mb'])} |",
            "",
        ]
        if p["rss_samples_mb"]:
            trace = ", ".join(f"{_num(raw)} / {_num(used)}" for _, raw, used in p["rss_samples_mb"])
            lines += [f"RSS / in use after each tenth of the phase [MB]: {trace}.", ""]
        for err in p["first_exceptions"]:
            where = ", ".join(
                f"{k} {err[k]}"
                for k in ("episode", "world", "robots", "seed", "planner")
                if k in err
            )
            lines += [
                f"- {where}, in `{err['stage']}`: `{err['type']}: {err['message']}`",
                "",
                "  ```",
                *(f"  {line}" for line in err["traceback"].splitlines()),
                "  ```",
            ]
        lines += [f"- warning: {w}" for w in p["first_warnings"]]
        if p["first_exceptions"] or p["first_warnings"]:
            lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"


def write_results(out: Path, result: Mapping[str, Any]) -> None:
    """Write ``soak.json`` and ``soak.md`` into ``out``, each atomically."""
    atomic_write_json(out / JSON_NAME, result)
    atomic_write_text(out / MD_NAME, markdown(result))
