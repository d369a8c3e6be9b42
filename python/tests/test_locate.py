"""tagnav.locate: the CLI's `locate` bit for bit, configs as dicts or files, ranging models."""

import json

import numpy as np
import pytest

import tagnav
from conftest import (RANGING_DATA, SONG_CONFIG, assert_arrays_identical, cli_errors, run_cli)


@pytest.mark.parametrize("method", ["fusion-ekf", "fukf", "rfid-ekf", "multilateration", "dr"])
def test_song_methods_equal_the_cli_bit_for_bit(tmp_path, song_drive, method):
    ds, directory = song_drive
    config = tmp_path / "config.yaml"
    config.write_text(json.dumps(SONG_CONFIG))
    run_cli("locate", directory, "--method", method, "--config", config, "-o", tmp_path / "cli.csv")
    run = tagnav.locate(ds, method, config=SONG_CONFIG)
    assert len(run.estimates) > 0
    # The file Python writes is the CLI's, byte for byte ...
    run.write_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    # ... and the arrays returned are what the CLI's file holds, at full precision.
    assert_arrays_identical(run.estimates, tagnav.read_estimates(tmp_path / "cli.csv"))
    # The same with the config given as the CLI's file.
    assert_arrays_identical(tagnav.locate(directory, method, config=config).estimates,
                            run.estimates)


def test_togashi_equals_the_cli_bit_for_bit(tmp_path, togashi_drive):
    ds, directory = togashi_drive
    run_cli("locate", directory, "--method", "togashi", "-o", tmp_path / "cli.csv")
    run = tagnav.locate(ds, "togashi")
    run.write_csv(tmp_path / "py.csv")
    assert len(run.estimates) > 0
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()


def test_summary_accounts_for_every_event(song_drive):
    ds, _ = song_drive
    estimates, summary = tagnav.locate(ds, "fusion-ekf", config=SONG_CONFIG)
    events = len(ds.rfid) + len(ds.imu) + len(ds.wheel) + len(ds.compass)
    assert summary["events_total"] == events
    accounted = (summary["events_used"] + sum(summary["ignored"].values())
                 + sum(summary["rejected"].values()))
    assert accounted == events
    assert summary["estimates"] == len(estimates)
    assert summary["method"] == "fusion-ekf"
    assert summary["wall_time_s"] > 0


def test_a_ranging_model_object_or_file_equals_the_cli_ranging_option(tmp_path, song_drive):
    ds, directory = song_drive
    samples = tagnav.read_samples(RANGING_DATA / "tunnel_samples.csv")
    model = tagnav.calibrate(samples["distance"], samples["rssi"], model="log-distance")
    model.save(str(tmp_path / "model.txt"))
    run_cli("locate", directory, "--method", "rfid-ekf", "--ranging", tmp_path / "model.txt",
            "-o", tmp_path / "cli.csv")
    by_object = tagnav.locate(ds, "rfid-ekf", ranging=model)
    by_file = tagnav.locate(ds, "rfid-ekf", ranging=tmp_path / "model.txt")
    by_object.write_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert_arrays_identical(by_object.estimates, by_file.estimates)
    # The model is used: the config's log-distance fallback gives other estimates.
    fallback = tagnav.locate(ds, "rfid-ekf", config=SONG_CONFIG)
    assert not np.array_equal(fallback.estimates["x"], by_object.estimates["x"])


def test_unknown_method_and_bad_option_raise_the_cli_text(tmp_path, song_drive):
    ds, directory = song_drive
    cli = run_cli("locate", directory, "--method", "no-such-method", "-o", tmp_path / "x.csv",
                  check=False)
    with pytest.raises(tagnav.Error) as raised:
        tagnav.locate(ds, "no-such-method")
    assert str(raised.value).split("\n") == cli_errors(cli)

    config = tmp_path / "bad.yaml"
    config.write_text("no_such_option: 3\n")
    cli = run_cli("locate", directory, "--method", "fusion-ekf", "--config", config,
                  "-o", tmp_path / "x.csv", check=False)
    with pytest.raises(tagnav.Error) as raised:
        tagnav.locate(ds, "fusion-ekf", config=config)
    assert str(raised.value).split("\n") == cli_errors(cli)
    with pytest.raises(tagnav.Error, match="no_such_option"):
        tagnav.locate(ds, "fusion-ekf", config={"no_such_option": 3})


def test_estimates_round_trip_through_csv(tmp_path, song_drive):
    ds, _ = song_drive
    run = tagnav.locate(ds, "fukf", config=SONG_CONFIG)
    tagnav.write_estimates(run.estimates, str(tmp_path / "e.csv"))
    assert_arrays_identical(tagnav.read_estimates(str(tmp_path / "e.csv")), run.estimates)
    assert run.estimates.dtype == tagnav.estimates_dtype()
