"""The set-up study: the unknowns as checked config fields, the held-in statistics, the grid, `identify`."""
import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Box

from pps_drake.config import RunConfig, load_run_config_text
from pps_drake.errors import ConfigError
from pps_drake.experiments.identify import distance, held_in_statistics, log_ratio, paper_statistics
from pps_drake.experiments.identify_study import default_grid, load_grid, with_changes


def run(*args):
    exe = shutil.which("pps-drake") or str(Path(sys.executable).with_name("pps-drake"))
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("change, named", [
    ({"world.scene.block_size": [0.06, 0.035, 0.11]}, "scene.block_size"),  # wider than the open pads
    ({"world.scene.block_size": [0.035, 0.035, 0.30]}, "scene.block_size"),
    ({"world.scene.table_top_z": 1.4}, "scene.table_top_z"),
    ({"world.scene.table_xy": [2.0, 0.0]}, "scene.table_xy"),
    ({"world.camera.fov_y_degrees": 10.0}, "camera.fov_y_degrees"),
    ({"world.camera.z_near": 2.0}, "camera.z_near"),
    ({"world.camera.position": [0.25, 0.05, 4.0]}, "camera.position"),
])
def test_an_unknown_out_of_its_physical_range_is_one_line_naming_it(change, named):
    with pytest.raises(ConfigError, match=named) as error:
        with_changes(RunConfig(), change).validate()
    assert "\n" not in str(error.value)


def test_a_resized_block_is_what_the_world_sees_with_the_inertia_of_a_solid_box():
    from pps_drake.sim.world import build_world
    config = with_changes(RunConfig(), {"world.scene.block_size": [0.05, 0.04, 0.15], "world.scene.blocks": ["red"]})
    world = build_world(config.world)
    body = world.plant.GetBodyByName("red_block", world.models.blocks["red"])
    (geometry,) = world.plant.GetCollisionGeometriesForBody(body)
    shape = world.scene_graph.model_inspector().GetShape(geometry)
    assert isinstance(shape, Box) and np.allclose(shape.size(), [0.05, 0.04, 0.15])
    unit_inertia = np.diag(body.default_rotational_inertia().CopyToFullMatrix3()) / body.default_mass()
    assert np.allclose(unit_inertia, np.array([0.04 ** 2 + 0.15 ** 2, 0.05 ** 2 + 0.15 ** 2, 0.05 ** 2 + 0.04 ** 2]) / 12,
                       rtol=1e-4)
    from pps_drake.sim.models import block_pose_on_table
    X = block_pose_on_table(config.world.scene, 0.8, 0.0)
    assert X.translation()[2] == pytest.approx(config.world.scene.table_top_z + 0.075, abs=1e-3)  # stands on the table


def test_the_paper_is_at_distance_zero_and_a_zero_count_stays_finite():
    paper = paper_statistics()
    assert distance({k: list(v) for k, v in paper.items()}) == 0.0
    assert paper["exp4.palm.mask"] == (39, 306) and paper["exp5.placements_with_candidates"] == (39, 40)
    assert np.isfinite(log_ratio((0, 306), (39, 306))) and log_ratio((0, 306), (39, 306)) < 0


def test_held_in_statistics_are_counts_of_the_paper_s_kinds_and_deterministic(small_graph):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=dataclasses.replace(config.reach, trials=3))
    first = held_in_statistics(config, graph, trajectories=6)
    assert set(first["statistics"]) == set(paper_statistics())
    for count, total in first["statistics"].values():
        assert total is None or 0 <= count <= total
    assert first["statistics"]["exp4.palm.mask"][1] == first["details"]["exp2_observations"] <= 18
    assert first["statistics"]["exp5.placements_with_candidates"][1] == 3
    assert first["details"]["home_palm_seen"] is True  # the hand-picked camera sees the hand at home, by design
    assert held_in_statistics(config, graph, trajectories=6) == first


def test_the_default_grid_has_thirty_set_ups_each_valid_and_named_apart():
    grid = default_grid()
    assert len(grid) >= 30 and len({s.name for s in grid}) == len(grid)
    for spec in grid:
        spec.config.validate()
    assert {s.unknown for s in grid} >= {"none", "camera", "depth range", "table", "blocks", "nodes", "joint"}


def test_a_bad_grid_is_one_line(tmp_path):
    missing = tmp_path / "none.yaml"
    with pytest.raises(ConfigError, match="grid file not found"):
        load_grid(missing)
    bad = tmp_path / "bad.yaml"
    bad.write_text("setups:\n  - name: wide\n    config: {world: {scene: {block_size: [0.2, 0.2, 0.1]}}}\n")
    with pytest.raises(ConfigError, match="set-up 'wide': scene.block_size"):
        load_grid(bad)
    unnamed = tmp_path / "unnamed.yaml"
    unnamed.write_text("setups:\n  - config: {babble: {nodes: 50}}\n")
    with pytest.raises(ConfigError, match="a name of its own"):
        load_grid(unnamed)


def test_identify_writes_its_study_and_a_rerun_reuses_each_set_up(tmp_path):
    grid = tmp_path / "grid.yaml"
    grid.write_text("setups:\n"
                    "  - {name: hand-picked, unknown: none, config: {babble: {nodes: 60}, reach: {trials: 2},"
                    " world: {camera: {position: [0.25, 0.05, 2.05], fov_y_degrees: 45.0}}}}\n"
                    "  - {name: N 90, unknown: nodes, config: {babble: {nodes: 90}, reach: {trials: 2}}}\n"
                    "  - {name: wide lens, unknown: camera, config: {babble: {nodes: 60}, reach: {trials: 2},"
                    " world: {camera: {fov_y_degrees: 60.0}}}}\n")
    out = tmp_path / "study"
    first = run("identify", "--out", str(out), "--grid", str(grid), "--trajectories", "3", "--workers", "2", "--json")
    assert first.returncode == 0, first.stderr
    study = json.loads(first.stdout)
    assert [s["name"] for s in study["setups"]] == ["hand-picked", "N 90", "wide lens"]
    assert study["setups"][2]["changes"]["world.camera.fov_y_degrees"] == 60.0
    assert study["nodes_for_paper_density"] is None  # the N set-ups also change reach.trials: no pure N series
    for name in ("identify.json", "identify.md", "identify.png"):
        assert (out / name).stat().st_size > 0
    assert "| **paper** |" in (out / "identify.md").read_text() and "home hand seen" in (out / "identify.md").read_text()
    assert study["closest_with_home_palm_seen"] == "hand-picked"  # the only camera here that sees it
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("setups/*/statistics.json")}
    again = run("identify", "--out", str(out), "--grid", str(grid), "--trajectories", "3", "--json")
    assert again.returncode == 0 and json.loads(again.stdout)["setups"] == study["setups"]
    assert {p: p.stat().st_mtime_ns for p in out.glob("setups/*/statistics.json")} == stamps  # reused, not redone
    assert load_run_config_text((out / "setups" / "wide-lens" / "config.yaml").read_text()).world.camera.fov_y_degrees == 60.0
    grid.write_text(grid.read_text().replace("fov_y_degrees: 60.0", "fov_y_degrees: 55.0"))  # same name, other set-up
    refused = run("identify", "--out", str(out), "--grid", str(grid), "--trajectories", "3")
    assert refused.returncode == 2 and "holds the work of another set-up" in refused.stderr
    assert refused.stderr.count("\n") == 1 and refused.stderr.startswith("pps-drake: error: ")
