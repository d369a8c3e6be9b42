"""tagnav.evaluate: the metrics of `tagnav evaluate --json --per-epoch`, per-epoch arrays."""

import json
import math

import numpy as np
import pytest

import tagnav
from conftest import SONG_CONFIG, VALID_SMALL, cli_errors, run_cli


def assert_same_value(python_value, json_value, key):
    if json_value is None:
        assert python_value is None, key
    elif isinstance(json_value, dict):
        assert isinstance(python_value, dict), key
        for name, value in json_value.items():
            assert_same_value(python_value[name], value, f"{key}.{name}")
    else:
        assert python_value == json_value, key  # exact: the CLI prints shortest round-trip text


@pytest.mark.parametrize("options,flags", [({}, []), ({"exclude_ends": True}, ["--exclude-ends"]),
                                           ({"window": (5, 20)}, ["--window", "5", "20"])])
def test_metrics_equal_the_cli_json(tmp_path, song_drive, options, flags):
    ds, directory = song_drive
    run = tagnav.locate(ds, "fusion-ekf", config=SONG_CONFIG)
    run.write_csv(tmp_path / "e.csv")
    cli = json.loads(run_cli("evaluate", directory, tmp_path / "e.csv", "--json", "--per-epoch",
                             *flags).stdout)
    metrics = tagnav.evaluate(ds, run, **options)
    for key, value in cli.items():
        if key != "per_epoch":
            assert_same_value(metrics[key], value, key)
    per_epoch = metrics["per_epoch"]
    assert len(per_epoch["t"]) == len(cli["per_epoch"]) == metrics["epochs_scored"] > 0
    for name in cli["per_epoch"][0]:
        expected = [np.nan if row[name] is None else row[name] for row in cli["per_epoch"]]
        np.testing.assert_array_equal(per_epoch[name], expected, err_msg=name)
    assert metrics["consistency"]["epochs"] > 0  # fusion-ekf reports a covariance
    # The error CDF is the sorted horizontal errors.
    np.testing.assert_array_equal(metrics["cdf"]["error_m"], np.sort(per_epoch["horizontal_m"]))
    assert metrics["cdf"]["fraction"][-1] == 1.0
    # RMS from the per-epoch array, to round-off.
    rms = math.sqrt(np.mean(per_epoch["horizontal_m"] ** 2))
    assert metrics["horizontal_m"]["rms"] == pytest.approx(rms, rel=1e-12)


def test_estimates_may_be_a_file_or_a_dict_of_columns(tmp_path, song_drive):
    ds, directory = song_drive
    run = tagnav.locate(ds, "dr", config=SONG_CONFIG)
    run.write_csv(tmp_path / "e.csv")
    from_result = tagnav.evaluate(directory, run)
    from_file = tagnav.evaluate(ds, tmp_path / "e.csv")
    from_columns = tagnav.evaluate(ds, {"t": run.estimates["t"], "x": run.estimates["x"],
                                        "y": run.estimates["y"], "z": run.estimates["z"]})
    assert from_file["horizontal_m"] == from_result["horizontal_m"]
    # Position-only columns: the same horizontal errors, no speed or yaw errors.
    assert from_columns["horizontal_m"] == from_result["horizontal_m"]
    assert from_columns["speed_abs_mps"] is None


def test_bad_estimates_and_missing_truth_raise(tmp_path, song_drive):
    ds, _ = song_drive
    with pytest.raises(tagnav.Error, match="estimates: y: missing column"):
        tagnav.evaluate(ds, {"t": [1.0], "x": [0.0]})
    with pytest.raises(tagnav.Error, match="non-decreasing time"):
        tagnav.evaluate(ds, {"t": [2.0, 1.0], "x": [0.0, 0.0], "y": [0.0, 0.0]})
    no_truth = ds.copy()
    no_truth.groundtruth = {k: [] for k in ("t", "x", "y", "z", "yaw", "speed", "lane")}
    with pytest.raises(tagnav.Error, match="ground truth"):
        tagnav.evaluate(no_truth, {"t": [1.0], "x": [0.0], "y": [0.0]})


def test_a_bad_estimates_file_raises_the_cli_text(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0,1,2\n1,nan,2\n")
    cli = run_cli("evaluate", VALID_SMALL, bad, check=False)
    with pytest.raises(tagnav.Error) as raised:
        tagnav.evaluate(VALID_SMALL, bad)
    assert str(raised.value).split("\n") == cli_errors(cli)
