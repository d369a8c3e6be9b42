"""tagnav.simulate: from a scenario file or a dict, equal to `tagnav simulate`."""

import json

import pytest

import tagnav
from conftest import SONG_TUNNEL, SOURCE_DIR, assert_same_files, cli_errors, run_cli


def test_simulate_file_equals_the_cli_byte_for_byte(tmp_path):
    scenario = SOURCE_DIR / "scenarios" / "togashi_back_2.yaml"
    run_cli("simulate", scenario, "-o", tmp_path / "cli", "--seed", 3)
    ds = tagnav.simulate(scenario, seed=3)
    tagnav.write_dataset(ds, tmp_path / "py")
    assert_same_files(tmp_path / "cli", tmp_path / "py")


def test_simulate_dict_equals_the_same_scenario_as_a_file(tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_text(json.dumps(SONG_TUNNEL))  # JSON is YAML
    from_dict = tagnav.simulate(SONG_TUNNEL)
    from_file = tagnav.simulate(path)
    from_dict.write(str(tmp_path / "a"))
    from_file.write(str(tmp_path / "b"))
    # dataset.yaml's provenance names the scenario's source; everything else is identical.
    yaml_a = (tmp_path / "a" / "dataset.yaml").read_text()
    yaml_b = (tmp_path / "b" / "dataset.yaml").read_text()
    assert "<scenario dict>" in yaml_a
    assert yaml_a.replace("<scenario dict>", str(path)) == yaml_b
    (tmp_path / "a" / "dataset.yaml").unlink()
    (tmp_path / "b" / "dataset.yaml").unlink()
    assert_same_files(tmp_path / "a", tmp_path / "b")
    assert len(from_dict.imu) > 0 and len(from_dict.groundtruth) > 0


def test_the_seed_changes_the_noise_and_defaults_to_the_scenario_seed(tmp_path):
    default = tagnav.simulate(SONG_TUNNEL)
    same = tagnav.simulate(SONG_TUNNEL, seed=SONG_TUNNEL["seed"])
    other = tagnav.simulate(SONG_TUNNEL, seed=SONG_TUNNEL["seed"] + 1)
    assert (default.imu == same.imu).all()
    assert not (default.imu["ax"] == other.imu["ax"]).all()


def test_a_bad_scenario_raises_the_cli_error_text(tmp_path):
    bad = dict(SONG_TUNNEL, road=dict(SONG_TUNNEL["road"], length_m=-5))
    path = tmp_path / "bad.yaml"
    path.write_text(json.dumps(bad))
    cli = run_cli("simulate", path, "-o", tmp_path / "out", check=False)
    assert cli.returncode == 1
    with pytest.raises(tagnav.Error) as raised:
        tagnav.simulate(path)
    assert str(raised.value).split("\n") == cli_errors(cli)
    assert "road.length_m" in str(raised.value)
    with pytest.raises(tagnav.Error, match="<scenario dict>.*road.length_m"):
        tagnav.simulate(bad)
