"""Results under ``benchmarks/results/`` name their code (benchmarks.provenance).

Every check runs in a tiny git repository made for the test, with a fake
``benchmarks/results/`` folder, so the state of this checkout never matters.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import subprocess

import pytest

from benchmarks import provenance
from benchmarks import run as bench
from tests.test_runner import PLANNERS

REFUSED = "uncommitted changes to tracked files"


def git(repo, *args) -> bytes:
    return subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True).stdout


@pytest.fixture
def repo(tmp_path):
    """A committed repository: seven code files and one committed result."""
    root = tmp_path / "repo"
    (root / "benchmarks" / "results").mkdir(parents=True)
    for i in range(7):
        (root / f"code{i}.py").write_text(f"X = {i}\n")
    (root / "benchmarks" / "results" / "grid.md").write_text("# old\n")
    git(root, "init", "-q")
    git(root, "add", ".")
    git(root, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "start")
    return root


def head(repo) -> str:
    return git(repo, "rev-parse", "HEAD").decode().strip()


def test_a_clean_tree_passes_and_names_its_commit(repo):
    (repo / "notes.txt").write_text("untracked files do not count\n")
    (repo / "benchmarks" / "results" / "grid.md").write_text("# new results\n")
    record = provenance.check_clean(repo / "benchmarks" / "results" / "x")
    assert record == {"commit": head(repo), "dirty": False, "diff_sha256": None}
    assert provenance.check_clean(repo / "benchmarks" / "results") == record


def test_a_dirty_tree_is_refused_unless_allowed(repo):
    out = repo / "benchmarks" / "results" / "leaderboard"
    (repo / "code0.py").write_text("X = 'changed'\n")
    with pytest.raises(provenance.DirtyTreeError, match=REFUSED) as err:
        provenance.check_clean(out)
    message = str(err.value)
    assert "(code0.py)" in message and "--allow-dirty" in message and str(out) in message
    for i in range(1, 7):
        (repo / f"code{i}.py").write_text("X = None\n")
    with pytest.raises(ValueError, match=r"code4\.py and 2 more\)"):
        provenance.check_clean(out)
    record = provenance.check_clean(out, allow_dirty=True)
    digest = hashlib.sha256(git(repo, "diff", "HEAD")).hexdigest()
    assert record == {"commit": head(repo), "dirty": True, "diff_sha256": digest}
    assert not out.exists()


def test_folders_outside_the_results_are_never_refused(repo, tmp_path):
    (repo / "code0.py").write_text("X = 'changed'\n")
    record = provenance.check_clean(tmp_path / "scratch")  # this code's own checkout
    assert set(record) == {"commit", "dirty", "diff_sha256"}
    assert provenance.results_checkout(tmp_path / "scratch") is None
    assert provenance.results_checkout(repo / "benchmarks" / "results" / "a" / "b") == repo


def test_the_runner_refuses_then_records_the_diff_hash(repo, capsys):
    out = repo / "benchmarks" / "results" / "leaderboard_small"
    argv = ["--worlds", "maze", "--planners", "greedy", "--robots", "1", "--seeds", "2000"]
    argv += ["--workers", "0", "--small", "--max-cycles", "40", "--no-progress", "--out", str(out)]
    (repo / "code3.py").write_text("X = 'changed'\n")
    with pytest.raises(SystemExit) as exc:
        bench.main(argv, planners=PLANNERS)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"mrlsp-bench: error: refusing to write results into {out}" in err
    assert "(code3.py)" in err and "--allow-dirty" in err
    assert not out.exists()
    assert bench.main([*argv, "--allow-dirty"], planners=PLANNERS) == 0
    info = json.loads((out / "run_info.json").read_text())
    digest = hashlib.sha256(git(repo, "diff", "HEAD")).hexdigest()
    assert info["run"]["provenance"] == {"commit": head(repo), "dirty": True, "diff_sha256": digest}


@pytest.mark.parametrize(
    ("module", "argv"),
    [
        ("benchmarks.bench_env", []),
        ("benchmarks.bench_grid", []),
        ("benchmarks.bench_learning", []),
        ("benchmarks.bench_mrlsp", []),
        ("benchmarks.bench_planner_step", []),
        ("benchmarks.bench_goal_field", []),
        ("benchmarks.world_stats", []),
        ("benchmarks.soak", []),
        ("benchmarks.full", ["--small", "--no-videos"]),
        (
            "benchmarks.sweep",
            ["--world", "maze", "--planner", "mrlsp", "--param", "samples=200", "--small"],
        ),
    ],
)
def test_every_results_writer_refuses_a_dirty_tree(repo, capsys, module, argv):
    out = repo / "benchmarks" / "results" / "x"
    (repo / "code1.py").write_text("X = 'changed'\n")
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert REFUSED in err and "(code1.py)" in err and "--allow-dirty" in err
    assert not out.exists()


def test_machine_names_the_processor_and_its_widest_vector_instructions(monkeypatch):
    x86 = (
        "processor\t: 0\nvendor_id\t: GenuineIntel\n"
        "model name\t: Intel(R) Xeon(R)   Processor @ 2.00GHz\n"
        "flags\t\t: fpu sse4_2 avx avx2 avx512f avx512bw\n\n"
        "processor\t: 1\nmodel name\t: another name\nflags\t\t: fpu\n"
    )
    # The first processor's name (spaces collapsed) and its widest set, not the second's.
    assert provenance.cpu_model(x86) == "Intel(R) Xeon(R) Processor @ 2.00GHz (avx512f)"
    older = x86.replace(" avx512f avx512bw", "")
    assert provenance.cpu_model(older) == "Intel(R) Xeon(R) Processor @ 2.00GHz (avx2)"
    arm = "processor\t: 0\nFeatures\t: fp asimd evtstrm\nCPU part\t: 0xd0c\n"
    monkeypatch.setattr(provenance.platform, "processor", lambda: "aarch64")
    assert provenance.cpu_model(arm) == "aarch64 (asimd)"  # no model name: the platform's
    monkeypatch.setattr(provenance, "cpu_model", lambda: "Some CPU (avx2)")
    text = provenance.machine("numpy", "no-such-distribution-here")
    platform_name, cpu, cpus, python, numpy, ours = text.split(", ")
    assert cpu == "Some CPU (avx2)" and cpus.endswith(" CPUs") and python.startswith("Python ")
    assert numpy.startswith("numpy ") and ours.startswith("mrlsp-env ")  # missing: left out
