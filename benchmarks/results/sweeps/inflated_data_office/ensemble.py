"""Office validation sweep with an ensemble of subgoal networks (an experiment, issue 15).

The planners take the mean of the members' ``P_S``, ``R_S`` and ``R_E`` (probabilities,
not logits, are averaged). The package had no ensemble estimator when these sweeps ran;
this script patches ``agents.learned._estimator`` so that ``weights='ensemble'`` loads the
members named by ``--members`` and runs ``benchmarks.sweep`` in this process (``--workers
0``, so the patch holds). The records were made with a mean class of its own, since
replaced by the package's :class:`agents.learning.estimator.EnsembleEstimator`, which takes
the same mean; ``--param "weights=('a.pt','b.pt','c.pt')"`` does the same without this
script, and on seeds 1514 and 1541 it gave these records' costs and step counts
exactly. Example:

    S=benchmarks/results/sweeps
    python $S/inflated_data_office/ensemble.py --members agents/learning/weights/office.pt
        $S/stem_office/office_s1.pt $S/inflated_data_office/office_inflated.pt
        -- --world office --planner lsa_lsp --robots 1 --seeds 1500-1599 --out work/ens_lsa1

(one command line).
"""

from __future__ import annotations

import argparse
import sys


def main() -> int:
    """Patch the estimator loader and run the sweep given after ``--``."""
    argv = sys.argv[1:]
    split = argv.index("--") if "--" in argv else len(argv)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--members", nargs="+", required=True)
    args = parser.parse_args(argv[:split])
    from agents import learned
    from agents.learning.estimator import EnsembleEstimator
    from benchmarks import sweep

    ensemble = EnsembleEstimator.load(args.members)
    original = learned._estimator
    learned._estimator = lambda source: ensemble if str(source) == "ensemble" else original(source)
    return sweep.main([*argv[split + 1 :], "--param", "weights=ensemble", "--workers", "0"])


if __name__ == "__main__":
    raise SystemExit(main())
