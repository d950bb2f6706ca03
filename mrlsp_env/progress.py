"""The progress bar of the command-line tools (shown only on a terminal).

:func:`progress_bar` is shared by the learning commands (``agents.learning``) and the RL
trainer (``agents.rl.train``).
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["progress_bar"]


def progress_bar(total: int, desc: str, unit: str, enabled: bool, initial: int = 0) -> Any:
    """A ``tqdm`` bar; disabled (a no-op) unless ``enabled`` and stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        dynamic_ncols=True,
        disable=not (enabled and sys.stderr.isatty()),
    )
