"""Configuration: YAML round trip through Drake's loader; bad values are one-line errors."""
import dataclasses

import pytest

from pps_drake.config import WorldConfig, dump_config, load_world_config
from pps_drake.errors import ConfigError


def test_yaml_round_trip(tmp_path):
    config = WorldConfig(mode="dynamic")
    config.scene.blocks = ["red", "blue"]
    config.camera.fov_y_degrees = 50.0
    path = tmp_path / "world.yaml"
    path.write_text(dump_config(config))
    assert load_world_config(path) == config


def test_partial_yaml_keeps_defaults(tmp_path):
    path = tmp_path / "partial.yaml"
    path.write_text("mode: dynamic\nreflex:\n  enabled: true\n")
    config = load_world_config(path)
    assert config.mode == "dynamic" and config.reflex.enabled
    assert config.camera == WorldConfig().camera


@pytest.mark.parametrize("change, words", [
    (lambda c: dataclasses.replace(c, mode="fast"), "mode"),
    (lambda c: dataclasses.replace(c, home_q=[0.0] * 6), "home_q"),
    (lambda c: dataclasses.replace(c, home_aperture=120.0), "home_aperture"),
    (lambda c: dataclasses.replace(c, scene=dataclasses.replace(c.scene, blocks=["purple"])), "purple"),
    (lambda c: dataclasses.replace(c, control=dataclasses.replace(c.control, time_step=0.5)), "time_step"),
])
def test_out_of_range_values_are_named_in_one_line(change, words):
    with pytest.raises(ConfigError) as error:
        change(WorldConfig()).validate()
    assert words in str(error.value) and "\n" not in str(error.value)


def test_missing_and_malformed_files_are_one_line_errors(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_world_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("camera:\n  width: [1, 2]\n")
    with pytest.raises(ConfigError) as error:
        load_world_config(bad)
    assert "\n" not in str(error.value)
