"""The map seeds: which ranges train, validate and test, and how seeds are written.

Every world is ``generate(kind, seed)``, so a seed range *is* a set of maps. The project
keeps three apart (DESIGN.md section 8):

- :data:`TRAIN_SEEDS` (1000-1499): data for the subgoal network and the RL policies;
- :data:`VALIDATION_SEEDS` (1500-1599): checkpoint choice and every tuning sweep;
- :data:`TEST_SEEDS` (2000-2099): the leaderboard only. Nothing trains or tunes on them:
  :func:`refuse_test_seeds` is the one check that the generators, trainers and sweeps
  call.

Seeds on the command line are written as :func:`parse_seeds` reads them:
``"2000-2003,7,9"``.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "TEST_SEEDS",
    "TEST_SEEDS_TEXT",
    "TRAIN_SEEDS",
    "VALIDATION_SEEDS",
    "parse_seeds",
    "refuse_test_seeds",
]

TRAIN_SEEDS = range(1000, 1500)
VALIDATION_SEEDS = range(1500, 1600)
TEST_SEEDS = range(2000, 2100)
#: :data:`TEST_SEEDS` as :func:`parse_seeds` reads it (the leaderboard's default).
TEST_SEEDS_TEXT = f"{TEST_SEEDS.start}-{TEST_SEEDS.stop - 1}"


def parse_seeds(text: str) -> list[int]:
    """Parse ``"2000-2003,7,9"`` into ``[2000, 2001, 2002, 2003, 7, 9]``.

    Ranges are inclusive at both ends. Raises ``ValueError`` naming the bad part.
    """
    seeds: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        lo, sep, hi = part.partition("-")
        try:
            first, last = (int(lo), int(hi)) if sep else (int(part), int(part))
        except ValueError:
            raise ValueError(
                f"seeds: {part!r} is not an integer or a range like 2000-2099"
            ) from None
        if first < 0 or last < first:
            raise ValueError(f"seeds: range {part!r} must be non-negative and ascending")
        seeds.extend(range(first, last + 1))
    if not seeds:
        raise ValueError(f"seeds: {text!r} names no seed")
    return seeds


def refuse_test_seeds(seeds: Iterable[int], what: str, instead: str) -> list[int]:
    """Return ``seeds`` as a list; raise ``ValueError`` if any is a test map.

    Args:
        seeds: The seeds to check.
        what: What the seeds are for, as the message's subject (``"seeds"``,
            ``"eval_seeds"``).
        instead: The end of the message: what to use instead.
    """
    seeds = [int(s) for s in seeds]
    bad = sorted({s for s in seeds if s in TEST_SEEDS})
    if bad:
        raise ValueError(
            f"{what} {bad[:5]}{'...' if len(bad) > 5 else ''} are test maps "
            f"({TEST_SEEDS_TEXT}), which are for the leaderboard only; {instead}"
        )
    return seeds
