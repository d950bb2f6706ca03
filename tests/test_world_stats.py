"""``benchmarks.world_stats``: the world statistics against hand-worked grids and known
properties of the generated worlds."""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks import world_stats
from mrlsp_env.maps import maze, office
from mrlsp_env.maps.world import Semantic
from mrlsp_env.seeds import TEST_SEEDS


def test_holes_of_hand_drawn_masks():
    solid = np.zeros((9, 9), dtype=bool)
    solid[1:8, 1:8] = True
    assert world_stats.holes(solid) == 0
    ring = solid.copy()
    ring[3:6, 3:6] = False
    assert world_stats.holes(ring) == 1
    two = np.zeros((9, 15), dtype=bool)
    two[1:8, 1:14] = True
    two[3:6, 3:6] = False
    two[3:6, 9:12] = False
    assert world_stats.holes(two) == 2
    # A ring cut open is no loop; a mask touching the edge has the padded outside.
    cut = ring.copy()
    cut[4, 1:4] = False
    assert world_stats.holes(cut) == 0
    assert world_stats.holes(np.ones((4, 4), dtype=bool)) == 0


def test_floors_meet_within_a_hallway_width():
    vertical = (10, 50, 20, 20)
    assert world_stats.floors_meet(vertical, (30, 30, 0, 40), 11)  # crossing
    assert world_stats.floors_meet(vertical, (30, 30, 21, 40), 11)  # touching
    # Dilated by 5 on each side, floors 11 cells apart along the gap still touch ...
    assert world_stats.floors_meet(vertical, (61, 61, 0, 40), 11)
    # ... and 12 apart do not.
    assert not world_stats.floors_meet(vertical, (62, 62, 0, 40), 11)


def test_rooms_and_doors_of_a_hand_built_grid():
    sem = np.zeros((12, 20), dtype=np.uint8)
    sem[5:7, :] = Semantic.HALLWAY
    sem[1:4, 1:6] = Semantic.ROOM  # one door down to the hallway
    sem[4, 2:4] = Semantic.DOOR
    sem[8:11, 8:14] = Semantic.ROOM  # two doors up to the hallway
    sem[7, 8:10] = Semantic.DOOR
    sem[7, 12:14] = Semantic.DOOR
    rooms, connecting, per_room = world_stats._doors_per_room(sem)
    assert (rooms, connecting, per_room) == (2, 1, 1.5)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 1000, 1001])
def test_office_statistics_agree_with_the_layout(seed):
    cfg = office.OfficeConfig() if seed >= 1000 else office.OfficeConfig.small()
    world, layout = office.generate_with_layout(seed, cfg)
    stats = world_stats.measure(world, layout)
    # Euler on a connected network of straight hallways: loops = meetings - lines + 1.
    assert stats["hallway_loops"] == stats["hallway_intersections"] - stats["hallways"] + 1
    assert stats["rooms"] == len(layout.rooms)
    assert stats["connecting_rooms"] == layout.connecting_rooms
    assert stats["free_space_loops"] >= stats["hallway_loops"]
    assert stats["free_fraction"] == pytest.approx(float((world.occupancy == 0).mean()))
    assert sum(stats[f"start_goal_in_{p}"] for p in ("room", "hallway", "door")) == 1.0
    assert stats["start_goal_path_cells"] >= cfg.min_start_goal_path_cells
    # The robots start half way along the generator's path.
    assert stats["midpoint_goal_path_cells"] == pytest.approx(
        stats["start_goal_path_cells"] / 2, abs=1.5
    )


def test_maze_statistics_and_a_missing_layout():
    stats = world_stats.measure(maze.generate(3, maze.MazeConfig.small()))
    assert set(stats) == {
        "free_fraction",
        "start_goal_path_cells",
        "midpoint_goal_path_cells",
        "free_space_loops",
    }
    assert stats["free_space_loops"] == 0  # a perfect maze has no loop
    with pytest.raises(ValueError, match="layout"):
        world_stats.measure(office.generate(0, office.OfficeConfig.small()))


def test_block_table_gives_the_range_of_the_block_means(tmp_path, monkeypatch):
    monkeypatch.setattr(world_stats, "BLOCK", 1)  # two blocks of one map each
    argv = ["--worlds", "maze", "--seeds", "1000", "--blocks", "1500-1501", "--out", str(tmp_path)]
    assert world_stats.main(argv) == 0
    result = json.loads((tmp_path / "worlds.json").read_text())
    paths = [b["means"]["midpoint_goal_path_cells"] for b in result["blocks"]["maze"]]
    assert len(paths) == 2
    expected = world_stats._fmt(min(paths)) + " to " + world_stats._fmt(max(paths))
    row = next(
        line
        for line in (tmp_path / "worlds.md").read_text().splitlines()
        if line.startswith("| range of the 2 block means |")
    )
    assert row.rstrip(" |").endswith(expected)


def test_default_blocks_leave_out_the_test_maps():
    assert not set(world_stats.DEFAULT_BLOCKS) & set(TEST_SEEDS)
    assert len(world_stats.DEFAULT_BLOCKS) % world_stats.BLOCK == 0


def test_command_writes_the_report(tmp_path, capsys):
    argv = ["--seeds", "1000-1002", "--blocks", "1500-1501", "--out", str(tmp_path)]
    assert world_stats.main(argv) == 0
    result = json.loads((tmp_path / "worlds.json").read_text())
    assert result["command"] == "python -m benchmarks.world_stats " + " ".join(argv)
    assert set(result["worlds"]) == {"office", "maze"}
    office_stats = result["worlds"]["office"]
    assert office_stats["maps"] == 3 and len(office_stats["per_map"]) == 3
    assert office_stats["stats"]["hallways"]["mean"] == 5.0
    assert "office2.py" in result["reference"]["office"]["source"]
    block = result["blocks"]["office"][0]
    pooled = result["blocks_pooled"]["office"]
    assert block["seeds"] == [1500, 1501] and pooled["maps"] == 2
    assert pooled["hallway_loops"]["mean"] == block["means"]["hallway_loops"]
    page = (tmp_path / "worlds.md").read_text()
    assert "| hallway_loops |" in page and "reference office2.py" in page
    assert "### How much a 100-map mean varies: office" in page
    # The reference's own block means are quoted under ours, with their pooled SE.
    assert "| 1200-1299 | 0.299 | 138 |" in page
    assert "| all 2100 maps, 1000-3099 (mean +- SE) | 0.299 | 145 +- 1.18 |" in page
    assert "| range of the 21 block means | 0.289 to 0.311 | 138 to 154 |" in page
    assert result["reference_blocks"]["office"][-1]["seeds"] == [1000, 3099]
    assert page in capsys.readouterr().out
    assert world_stats.main(["--seeds", "1000", "--blocks", "", "--out", str(tmp_path)]) == 0
    assert "blocks" not in json.loads((tmp_path / "worlds.json").read_text())
    with pytest.raises(SystemExit):
        world_stats.main(["--worlds", "castle"])
