"""Planner-setting sweeps (benchmarks.sweep)."""

from __future__ import annotations

import json

import pytest

from benchmarks import sweep
from tests.test_runner import records


def _settings(out, **kwargs):
    base = dict(
        world="maze",
        planner="mrlsp",
        params={"samples": (200, 500)},
        robots=(1,),
        seeds="1000-1001",
        baseline="known_map",
        out=out,
        workers=0,
        small=True,
        max_cycles=200,
        progress=False,
    )
    return sweep.SweepSettings(**{**base, **kwargs})


def test_tiny_sweep_writes_table_and_plot_and_resumes(tmp_path):
    out = sweep.run_sweep(_settings(tmp_path))
    rs = records(out)
    names = sorted({r["planner"] for r in rs})
    assert names == ["known_map", "mrlsp[samples=200]", "mrlsp[samples=500]"]
    assert len(rs) == 3 * 2 and all(r["error"] is None for r in rs)
    assert all(1000 <= r["seed"] <= 1001 for r in rs)
    text = (out / "sweep.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| mrlsp[samples=")]
    assert len(rows) == 2 and all(row.split(" | ")[2] == "2" for row in rows), rows
    assert "cost ratio to known_map" in text and "| known_map | 1 | 2 | 2/2 (100%)" in text
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((out / "sweep.json").read_text())["variants"] == names[1:]
    assert (out / "LEADERBOARD.md").exists()
    # Rerunning runs nothing; a wider grid runs only the new variant.
    before = (out / "results.jsonl").read_text()
    png = (out / "sweep.png").read_bytes()
    sweep.run_sweep(_settings(tmp_path))
    assert (out / "results.jsonl").read_text() == before
    assert (out / "sweep.png").read_bytes() == png
    sweep.run_sweep(_settings(tmp_path, params={"samples": (200, 500, 300)}, baseline=None))
    assert len(records(out)) == 3 * 2 + 2


@pytest.mark.parametrize("seeds", ["2000", "1990-2010", "1000,2099"])
def test_test_seeds_are_refused(tmp_path, seeds):
    with pytest.raises(ValueError, match=r"are test maps \(2000-2099\)"):
        sweep.run_sweep(_settings(tmp_path / "out", seeds=seeds))
    assert not (tmp_path / "out").exists()


def test_bad_parameters_raise_clearly(tmp_path):
    allowed = r"takes no parameter \['sample'\]; allowed: \[.*'samples'"
    with pytest.raises(ValueError, match=allowed):
        sweep.run_sweep(_settings(tmp_path, params={"sample": (1,)}))
    with pytest.raises(ValueError, match=r"mrlsp\[samples=0\]: samples must be a positive"):
        sweep.run_sweep(_settings(tmp_path, params={"samples": (0,)}))
    with pytest.raises(ValueError, match="unknown planner 'mr'; allowed"):
        sweep.run_sweep(_settings(tmp_path, planner="mr"))
    with pytest.raises(ValueError, match="unknown baseline 'oracle'"):
        sweep.run_sweep(_settings(tmp_path, baseline="oracle"))
    assert not any(tmp_path.iterdir())


def test_parse_params_and_names():
    params = sweep.parse_params(["samples=5000,15000", "exploration=100.5,500", "weights=maze"])
    assert params == {"samples": (5000, 15000), "exploration": (100.5, 500), "weights": ("maze",)}
    assert sweep.variant_name("mrlsp", {"samples": 5000, "weights": "maze"}) == (
        "mrlsp[samples=5000,weights='maze']"
    )
    # Commas inside brackets and quotes belong to one value (an ensemble's weights).
    assert sweep.parse_params(["weights=('a.pt', 'b.pt'),office,'x,y'"]) == {
        "weights": (("a.pt", "b.pt"), "office", "x,y")
    }
    for bad, message in [
        (["samples"], "is not NAME=VALUE"),
        (["samples="], "is not NAME=VALUE"),
        (["samples=1", "samples=2"], "given twice"),
        (["samples=1,1"], "names a value twice"),
        ([], "at least one --param"),
    ]:
        with pytest.raises(ValueError, match=message):
            sweep.parse_params(bad)


def test_cli_refuses_test_seeds(tmp_path, capsys):
    argv = ["--world", "maze", "--planner", "mrlsp", "--param", "samples=200"]
    with pytest.raises(SystemExit) as exc:
        sweep.main([*argv, "--seeds", "2000-2001", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    assert "are test maps (2000-2099)" in capsys.readouterr().err
