"""The leaderboard runner (benchmarks.run) and its tables (benchmarks.leaderboard)."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from benchmarks import run as bench
from benchmarks.records import TIMING_FIELDS, load_results, record_key
from benchmarks.stats import step_length_m
from mrlsp_env import grid
from mrlsp_env.maps.world import FREE

ROOT = Path(__file__).resolve().parents[1]
HAS_REGISTRY = importlib.util.find_spec("agents.registry") is not None
OUTPUTS = ("LEADERBOARD.md", "leaderboard.csv", "paired.csv", "run_info.json", "TIMING.md")


class GreedyAgent:
    """Oracle for tests: each robot takes the legal move that most shortens its true path."""

    name = "greedy"
    uses_true_world = True

    def reset(self, task, world=None, seed=None):
        assert world is not None
        self.task = task
        self.dist = grid.distance_field(world.occupancy == FREE, [world.goal_cell])

    def act(self, observations):
        n, step, res = self.task.num_headings, self.task.step_cells, self.task.resolution_m
        actions = {}
        for agent, obs in observations.items():
            x, y, _ = obs["pose"]
            best, choice = math.inf, n
            for a in np.flatnonzero(obs["action_mask"][:n]):
                bearing = 2 * math.pi * a / n
                row = round(y / res + step * math.sin(bearing))
                col = round(x / res + step * math.cos(bearing))
                if self.dist[row, col] < best:
                    best, choice = self.dist[row, col], int(a)
            actions[agent] = choice
        return actions


class StayAgent:
    """Never moves, so every episode times out; sees observations only."""

    name = "stay"
    uses_true_world = False

    def reset(self, task, world=None, seed=None):
        assert world is None
        self.stay = task.stay_action

    def act(self, observations):
        return dict.fromkeys(observations, self.stay)


class FlakyAgent(GreedyAgent):
    """Greedy, but raises on seed 2001."""

    name = "flaky"

    def reset(self, task, world=None, seed=None):
        super().reset(task, world, seed)
        self.seed = seed

    def act(self, observations):
        if self.seed == 2001:
            raise RuntimeError("flaky planner gave up")
        return super().act(observations)


class SlowGreedyAgent(GreedyAgent):
    """Greedy, slowly: a run of it lasts long enough to be killed part way."""

    def act(self, observations):
        time.sleep(0.03)
        return super().act(observations)


class GatedGreedyAgent(SlowGreedyAgent):
    """Slow greedy that waits at reset, except on seed 2000, until a gate file exists.

    The interrupt tests' handshake: ``MRLSP_TEST_GATE`` names the file, which the test
    creates only after it has sent its signal, so the run cannot finish first however
    busy the machine is; once the gate opens the workers' episodes end as usual.
    """

    def reset(self, task, world=None, seed=None):
        gate = os.environ.get("MRLSP_TEST_GATE")
        while gate and seed != 2000 and not os.path.exists(gate):
            time.sleep(0.02)
        super().reset(task, world, seed)


PLANNERS = {"greedy": GreedyAgent, "stay": StayAgent, "flaky": FlakyAgent}
SLOW_PLANNERS = {**PLANNERS, "greedy": SlowGreedyAgent}
GATED_PLANNERS = {**PLANNERS, "greedy": GatedGreedyAgent}
KILLED_RUN = """
import sys
from benchmarks import run as bench
from tests.test_runner import SLOW_PLANNERS, settings
bench.run_benchmark(settings(sys.argv[1]), planners=SLOW_PLANNERS)
"""
INTERRUPTED_CLI = """
import signal, sys
# A test run in the background of a non-interactive shell (as CI may be) inherits SIGINT
# ignored, and Python then installs no Ctrl-C handler: restore it, as a terminal has it.
signal.signal(signal.SIGINT, signal.default_int_handler)
from benchmarks import run as bench
from tests.test_runner import GATED_PLANNERS
raise SystemExit(bench.main(sys.argv[1:], planners=GATED_PLANNERS))
"""


def settings(out, **kwargs):
    base = dict(
        worlds=("office", "maze"),
        planners=("greedy", "stay"),
        robots=(1, 2),
        seeds="2000-2002",
        workers=0,
        out=out,
        small=True,
        max_cycles=40,
        progress=False,
    )
    return bench.Settings(**{**base, **kwargs})


def records(out):
    lines = (out / "results.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


def untimed(rs):
    return sorted(
        ({k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in rs),
        key=record_key,
    )


def test_tiny_run_writes_every_file(tmp_path):
    out = bench.run_benchmark(settings(tmp_path), planners=PLANNERS)
    for name in (*OUTPUTS, "config.json", "results.jsonl"):
        assert (out / name).is_file(), name
    assert sorted(p.name for p in out.glob("scatter_*.png")) == [
        "scatter_maze_greedy_vs_stay.png",
        "scatter_office_greedy_vs_stay.png",
    ]
    rs = records(out)
    assert len(rs) == 2 * 2 * 2 * 3
    assert len({record_key(r) for r in rs}) == len(rs)
    for r in rs:
        assert r["error"] is None
        assert len(r["distances_m"]) == r["robots"]
        assert r["decision_ms_mean"] >= 0 and r["wall_s"] > 0
        if r["planner"] == "greedy":
            assert r["success"] and r["cost_m"] > 0
            assert r["elapsed_m"] == pytest.approx(r["cost_m"])
        else:
            assert not r["success"] and r["cost_m"] is None and r["steps"] == 40
            step_m = step_length_m(r["world"], {"small_worlds": True})
            assert r["elapsed_m"] == pytest.approx(40 * step_m)
    for world in ("office", "maze"):
        assert (out / f"cost_vs_robots_{world}.png").stat().st_size > 0
    text = (out / "LEADERBOARD.md").read_text()
    assert "## office" in text and "## maze" in text and "3/3 (100%)" in text
    assert "(cost_vs_robots_maze.png)" in text and "### Cost of every episode" in text
    csv = (out / "leaderboard.csv").read_text().splitlines()
    assert len(csv) == 1 + 2 * 2 * 2
    assert json.loads((out / "config.json").read_text())["small_worlds"] is True


@pytest.mark.slow  # kill and resume
def test_pool_and_resume_after_a_killed_run(tmp_path):
    full, resumed = tmp_path / "full", tmp_path / "resumed"
    bench.run_benchmark(settings(full, workers=2), planners=PLANNERS)
    # A run killed part way: a subset done and the last line cut short.
    bench.run_benchmark(settings(resumed, seeds="2000-2001"), planners=PLANNERS)
    lines = (resumed / "results.jsonl").read_text().splitlines(keepends=True)
    (resumed / "results.jsonl").write_text("".join(lines[:-1]) + lines[-1][:25])
    bench.run_benchmark(settings(resumed, workers=2), planners=PLANNERS)
    rs = records(resumed)
    assert len(rs) == len({record_key(r) for r in rs}) == 24
    assert untimed(rs) == untimed(records(full))
    assert (resumed / "LEADERBOARD.md").read_bytes() == (full / "LEADERBOARD.md").read_bytes()
    for name in ("leaderboard.csv", "paired.csv", "scatter_office_greedy_vs_stay.png"):
        assert (resumed / name).read_bytes() == (full / name).read_bytes()
    # Everything is done: a third start runs nothing and changes no result.
    before = (resumed / "results.jsonl").read_text()
    bench.run_benchmark(settings(resumed), planners=PLANNERS)
    assert (resumed / "results.jsonl").read_text() == before


@pytest.mark.slow  # kill and resume
def test_resume_after_sigkill(tmp_path):
    killed, full = tmp_path / "killed", tmp_path / "full"
    bench.run_benchmark(settings(full), planners=PLANNERS)
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLED_RUN, str(killed)],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    try:
        deadline = time.monotonic() + 60
        results = killed / "results.jsonl"
        while not (results.exists() and results.read_text().count("\n") >= 3):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert 3 <= len(records(killed)) < 24
    bench.run_benchmark(settings(killed), planners=PLANNERS)
    rs = records(killed)
    assert len(rs) == len({record_key(r) for r in rs}) == 24
    assert untimed(rs) == untimed(records(full))


@pytest.mark.slow  # a subprocess run, interrupted and resumed; the power-cut test stays default
def test_sigint_stops_cleanly_and_resumes(tmp_path):
    interrupt_and_resume(tmp_path, "local")


def interrupt_and_resume(tmp_path, backend):
    """Ctrl-C a run of ``backend`` after its first record, check it, resume it."""
    interrupted, full = tmp_path / "interrupted", tmp_path / "full"
    bench.run_benchmark(settings(full), planners=PLANNERS)
    argv = ["--worlds", "office", "maze", "--planners", "greedy", "stay", "--robots", "1", "2"]
    argv += ["--seeds", "2000-2002", "--workers", "2", "--out", str(interrupted), "--small"]
    argv += ["--max-cycles", "40", "--no-progress", "--backend", backend]
    gate = tmp_path / "gate"
    proc = subprocess.Popen(
        [sys.executable, "-c", INTERRUPTED_CLI, *argv],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT), "MRLSP_TEST_GATE": str(gate)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # A bound on the wait, not a timing claim: starting Ray on a loaded 2-core machine
        # took more than 90 s once (CI beside a validation sweep).
        deadline = time.monotonic() + 240
        results = interrupted / "results.jsonl"
        while not (results.exists() and results.read_text().count("\n") >= 1):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        time.sleep(0.5)
        gate.touch()  # the held workers may go on now: the signal has been sent
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "interrupted:" in err and "run the same command again to resume" in err
    text = results.read_text()
    assert text.endswith("\n")
    done = records(interrupted)  # every line is whole JSON
    assert 1 <= len(done) < 24
    assert len({record_key(r) for r in done}) == len(done)
    bench.run_benchmark(settings(interrupted), planners=PLANNERS)
    rs = records(interrupted)
    assert len(rs) == len({record_key(r) for r in rs}) == 24
    assert untimed(rs) == untimed(records(full))


def test_truncated_last_line_is_repaired_and_bad_middle_line_raises(tmp_path):
    path = tmp_path / "results.jsonl"
    good = {"world": "maze", "planner": "p", "robots": 1, "seed": 1}
    path.write_text(json.dumps(good) + "\n" + '{"world": "ma')
    assert load_results(path) == [good]
    assert path.read_text() == json.dumps(good) + "\n"
    path.write_text('{"oops\n' + json.dumps(good) + "\n")
    with pytest.raises(ValueError, match=r"results.jsonl:1 is not valid JSON"):
        load_results(path)


def test_mismatched_config_raises_and_leaves_files(tmp_path):
    bench.run_benchmark(settings(tmp_path, worlds=("maze",), robots=(1,)), planners=PLANNERS)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(ValueError, match="use another --out"):
        bench.run_benchmark(
            settings(tmp_path, worlds=("maze",), robots=(1,), max_cycles=41), planners=PLANNERS
        )
    with pytest.raises(ValueError, match="use another --out"):
        bench.run_benchmark(
            settings(tmp_path, worlds=("maze",), robots=(1,), small=False), planners=PLANNERS
        )
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_results_without_config_raise(tmp_path):
    (tmp_path / "results.jsonl").write_text("")
    with pytest.raises(ValueError, match="use another --out"):
        bench.run_benchmark(settings(tmp_path), planners=PLANNERS)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"planners": ("greedy", "astar")}, r"unknown planners \['astar'\]; allowed: \['flaky'"),
        ({"worlds": ("office", "cave")}, r"unknown worlds \['cave'\]; allowed: \['maze', 'office'"),
        ({"seeds": "2005-2000"}, "must be non-negative and ascending"),
        ({"seeds": "20x0"}, "not an integer or a range"),
        ({"robots": (0,)}, "robots must be integers from 1 to 8"),
        ({"workers": -1}, "workers must be a non-negative integer"),
    ],
)
def test_bad_settings_raise_clearly(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        bench.run_benchmark(settings(tmp_path / "out", **kwargs), planners=PLANNERS)
    assert not (tmp_path / "out").exists()


def test_backend_settings_raise_clearly(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match=r"unknown backend 'dask'; allowed: \['local', 'ray'\]"):
        bench.run_benchmark(settings(tmp_path / "a", backend="dask"), planners=PLANNERS)
    with pytest.raises(ValueError, match="address 'auto' needs backend 'ray'"):
        bench.run_benchmark(settings(tmp_path / "b", address="auto"), planners=PLANNERS)
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    with pytest.raises(RuntimeError, match=r'pip install -e "\.\[ray\]"'):
        bench.run_benchmark(settings(tmp_path / "c", backend="ray"), planners=PLANNERS)
    assert not any((tmp_path / name).exists() for name in "abc")


def test_importing_the_runner_does_not_import_ray():
    code = (
        "import sys, benchmarks.run, benchmarks.sweep, benchmarks.full, benchmarks.leaderboard;"
        "import agents.learning.generate; assert 'ray' not in sys.modules, 'ray imported'"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True, timeout=60)


def test_cli_errors_are_usage_errors(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        bench.main(["--seeds", "2000-19", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "--seeds: seeds: range '2000-19' must be non-negative" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        bench.main(["--video", "maze", "greedy", "two", "2000"])
    assert "must be integers" in capsys.readouterr().err


def test_cli_settings():
    s = bench.parse_settings(["--quick", "--robots", "2", "--no-progress", "--max-cycles", "9"])
    assert not s.small_worlds and s.seeds == bench.QUICK_SEEDS and s.robots == (2,)
    assert not s.progress and s.max_cycles == 9
    assert (s.backend, s.address) == ("local", None)
    assert s.out_dir == bench.DEFAULT_QUICK_OUT
    small = bench.parse_settings(["--quick", "--small"])
    assert small.small_worlds and small.out_dir == bench.DEFAULT_SMALL_OUT
    # --quick limits mrlsp_100k to the paper's cell, unless --only says otherwise.
    known = {"mrlsp_100k": None, "greedy": None}
    assert bench.quick_defaults(s, known).only == (("mrlsp_100k", "office", 3),)
    assert bench.quick_defaults(s, {"greedy": None}).only == ()
    only = bench.parse_settings(["--quick", "--only", "greedy", "maze", "1"])
    assert bench.quick_defaults(only, known).only == (("greedy", "maze", 1),)
    plain = bench.parse_settings([])
    assert bench.quick_defaults(plain, known) == plain
    assert bench.parse_settings([]).out_dir == bench.DEFAULT_OUT
    assert bench.parse_settings([]).seeds == bench.TEST_SEEDS
    assert "Team sizes." in bench.build_parser().format_help()
    s = bench.parse_settings(["--backend", "ray", "--address", "auto"])
    assert (s.backend, s.address) == ("ray", "auto")
    config = bench.run_config(s)  # where episodes run does not change results
    assert "backend" not in json.dumps(config) and "address" not in json.dumps(config)
    assert config == bench.run_config(bench.parse_settings([]))


def test_failing_planner_is_recorded_and_the_run_goes_on(tmp_path):
    out = bench.run_benchmark(
        settings(tmp_path, planners=("flaky", "greedy"), worlds=("maze",)), planners=PLANNERS
    )
    rs = {record_key(r): r for r in records(out)}
    assert len(rs) == 2 * 2 * 3
    failed = [r for r in rs.values() if r["error"] is not None]
    assert sorted((r["planner"], r["seed"]) for r in failed) == [("flaky", 2001)] * 2
    for r in failed:
        assert r["error"]["type"] == "RuntimeError"
        assert r["error"]["message"] == "flaky planner gave up"
        assert "in act" in r["error"]["traceback"]
        assert not r["success"]
    assert rs[("maze", "flaky", 1, 2000)]["success"]
    assert "2/3 (67%), 1 errors" in (out / "LEADERBOARD.md").read_text()


def test_register_planner_and_real_planners_on_small_worlds(tmp_path, monkeypatch):
    if not HAS_REGISTRY:
        pytest.skip("agents.registry is not written yet")
    from agents import registry
    from benchmarks import leaderboard

    # Nine planners make 72 scatter plots, most of this test's time; the plots have
    # their own tests, so here each is a stand-in.
    monkeypatch.setattr(leaderboard, "scatter_png", lambda *args: b"png")

    registry.register_planner("test_greedy", GreedyAgent)
    try:
        names = ("test_greedy", *sorted(n for n in registry.PLANNERS if n != "test_greedy"))
        out = bench.run_benchmark(settings(tmp_path, planners=names, max_cycles=200, seeds="2000"))
    finally:
        registry.PLANNERS.pop("test_greedy", None)
    rs = records(out)
    assert len(rs) == 2 * len(names) * 2  # worlds x planners x team sizes, one seed
    errors = [(r["planner"], r["error"]["message"]) for r in rs if r["error"]]
    assert not errors, errors


def test_video(tmp_path):
    s = settings(tmp_path, video=("maze", "greedy", 2, 2000))
    path = bench.run_video(s, planners=PLANNERS)
    assert path == tmp_path / "videos" / "maze_greedy_2robots_2000.mp4"
    assert path.stat().st_size > 0


def test_leaderboard_cli_rebuilds_identical_tables(tmp_path):
    out = bench.run_benchmark(
        settings(tmp_path, worlds=("maze",)), planners=PLANNERS, command="the run"
    )
    before = (out / "LEADERBOARD.md").read_bytes()
    plot = (out / "cost_vs_robots_maze.png").read_bytes()
    (out / "LEADERBOARD.md").unlink()
    subprocess.run(
        [sys.executable, "-m", "benchmarks.leaderboard", str(out)],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=60,
    )
    assert (out / "LEADERBOARD.md").read_bytes() == before
    assert (out / "cost_vs_robots_maze.png").read_bytes() == plot
    info = json.loads((out / "run_info.json").read_text())
    assert info["run"]["command"] == "the run" and "rebuilt" in info  # the run's facts stay
    assert "Command: `the run`" in (out / "TIMING.md").read_text()


@pytest.mark.slow  # 25 s: the whole example leaderboard; the runner is tested above
def test_small_leaderboard_example(tmp_path):
    if not HAS_REGISTRY:
        pytest.skip("agents.registry is not written yet")
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "small_leaderboard.py"),
            "--out",
            str(tmp_path),
            "--seeds",
            "2000-2001",
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "# Leaderboard" in result.stdout


def test_full_leaderboard_with_gallery_and_summary(tmp_path):
    from benchmarks import full

    s = settings(tmp_path, planners=("greedy", "stay"), seeds="2000", robots=(1, 2, 3))
    summary = full.run_full(s, planners=PLANNERS, command="python -m benchmarks.full --small")
    assert summary == tmp_path / "SUMMARY.md"  # not the committed page: --out is not default
    assert len(records(tmp_path)) == 2 * 2 * 3
    names = sorted(p.name for p in (tmp_path / "videos").iterdir())
    assert len(names) == 2 * 2 * 3 * 2
    assert "office_greedy_3robots_2000.mp4" in names and "maze_stay_1robots_2000.png" in names
    for name in names:
        assert (tmp_path / "videos" / name).stat().st_size > 0
    assert (tmp_path / "videos" / "maze_stay_1robots_2000.png").read_bytes()[:4] == b"\x89PNG"
    text = summary.read_text()
    for needle in ("Command: `python -m benchmarks.full --small`", "Commit: `", "Machine: "):
        assert needle in text
    assert "## Video gallery" in text and "## maze" in text and "Wall time:" in text
    links = [part.split(")")[0] for part in text.split("](")[1:]]
    assert links and all((summary.parent / link).exists() for link in links), links
    gallery = (tmp_path / "GALLERY.md").read_text()
    assert "(videos/office_greedy_2robots_2000.mp4)" in gallery
    info = json.loads((tmp_path / "run_info.json").read_text())
    assert info["full"]["videos"] == 12 and info["full"]["wall_s"] > 0
    assert "Whole leaderboard" in (tmp_path / "TIMING.md").read_text()
    # Resuming records nothing again and keeps the leaderboard as it was.
    board = (tmp_path / "LEADERBOARD.md").read_bytes()
    full.run_full(s, planners=PLANNERS)
    info = json.loads((tmp_path / "run_info.json").read_text())
    assert info["full"]["videos"] == 0
    assert (tmp_path / "LEADERBOARD.md").read_bytes() == board


def test_only_limits_a_planner_to_its_cells(tmp_path):
    s = settings(tmp_path, only=(("greedy", "office", 2), ("greedy", "maze", 1)))
    cells = {(spec.planner, spec.world, spec.robots) for spec in bench.episode_specs(s, PLANNERS)}
    expected = {("greedy", "office", 2), ("greedy", "maze", 1)}
    expected |= {("stay", w, n) for w in ("office", "maze") for n in (1, 2)}
    assert cells == expected
    for only, message in [
        ((("astar", "office", 2),), r"unknown planners \['astar'\]"),
        ((("greedy", "cave", 2),), r"unknown worlds \['cave'\]"),
        ((("greedy", "office", 0),), "ROBOTS must be an integer from 1 to 8"),
        ((("greedy", "office"),), r"each entry is \(PLANNER, WORLD, ROBOTS\)"),
    ]:
        with pytest.raises(ValueError, match=message):
            bench.episode_specs(settings(tmp_path, only=only), PLANNERS)
    parsed = bench.parse_settings(["--only", "mrlsp", "office", "3", "--only", "rl", "maze", "1"])
    assert parsed.only == (("mrlsp", "office", 3), ("rl", "maze", 1))
    with pytest.raises(SystemExit):
        bench.parse_settings(["--only", "mrlsp", "office", "three"])


def test_full_run_plays_mrlsp_100k_only_where_the_paper_does(monkeypatch):
    from benchmarks import full

    seen = {}
    monkeypatch.setattr(full, "run_full", lambda settings, *a, **k: seen.update(s=settings))
    assert full.main(["--no-videos"]) == 0
    assert seen["s"].only == (("mrlsp_100k", "office", 3),)
    specs = bench.episode_specs(seen["s"], bench.registered_planners())
    assert {(s.world, s.robots) for s in specs if s.planner == "mrlsp_100k"} == {("office", 3)}
    assert len({(s.world, s.robots) for s in specs if s.planner == "mrlsp"}) == 6
    assert full.main(["--every-cell"]) == 0 and seen["s"].only == ()
    assert full.main(["--only", "rl", "maze", "2"]) == 0
    assert seen["s"].only == (("rl", "maze", 2),)
    # Planner sets without mrlsp_100k (tests, plug-ins) get no limit.
    assert full.main([], planners=PLANNERS) == 0 and seen["s"].only == ()
