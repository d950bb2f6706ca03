"""Office networks with the map-context input, in closed loop on validation maps 1500-1599.

The networks (``office_map_s<seed>.pt`` beside this file) take the team map around each
subgoal as well as the panorama (``python -m agents.learning.train --data data/office_map
--out data/office_map_s<seed>.pt --threads 1 --seed <seed> --map-context``, on the data of
``python -m agents.learning.generate --world office --seeds 1000-1499 --out data/office_map
--workers 2 --map-context``). Their sweeps are the folders ``<net>_lsa_lsp`` and
``<net>_mrlsp`` beside this file, compared seed for seed with the shipped network's records
by :func:`stem_office.compare.compare` (see its docstring), beside ``s1``, the same
architecture without the map, trained on the same samples (``stem_office/``). Writes
``compare.md``.

Run from the repository root: ``python benchmarks/results/sweeps/map_office/compare.py``.
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent
NETS = {
    "map_s0": "`office_map_s0.pt`: map context, seed 0 (the split of `s1`); held-out AUC"
    " 0.988 against 0.984 for `s1`",
    "map_s1": "`office_map_s1.pt`: map context, seed 1 (another split); held-out AUC 0.978"
    " against 0.975 for `stem_office/office_stem2_seed1.pt` on that split",
}


if __name__ == "__main__":
    from benchmarks.results.sweeps.stem_office import compare as stem

    nets = {"s1": stem.NETS["s1"], **NETS}
    title = "# Office networks with map context, validation maps 1500-1599"
    stem.compare(nets, HERE, title, __file__, dirs={"s1": stem.HERE})
