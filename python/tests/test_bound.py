"""tagnav.bound: the posterior Cramér-Rao bound of `tagnav bound` (docs/bound.md)."""

import json

import numpy as np
import pytest

import tagnav
from conftest import SONG_TUNNEL, run_cli

pytestmark = pytest.mark.skipif(not hasattr(tagnav._tagnav, "_bound"),
                                reason="this build has no bound module")

COLUMNS = ("t", "along_m", "cross_m", "horizontal_m", "smooth_along_m", "smooth_cross_m",
           "smooth_horizontal_m", "speed_mps", "yaw_rad", "readings")


def csv_rows(epochs):
    """The per-epoch arrays printed as write_bound_csv prints them (docs/bound.md, v1)."""
    rows = []
    for i in range(len(epochs["t"])):
        values = [epochs[c][i] for c in COLUMNS]
        rows.append("%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d" % tuple(values))
    return rows


def test_scenario_bound_equals_the_cli(tmp_path):
    scenario = tmp_path / "tunnel.yaml"
    scenario.write_text(json.dumps(SONG_TUNNEL))
    cli = json.loads(run_cli("bound", scenario, "--seed", 3, "-o", tmp_path / "cli.csv",
                             "--json").stdout)
    result = tagnav.bound(scenario, seed=3)
    lines = (tmp_path / "cli.csv").read_text().splitlines()
    data = [line for line in lines if not line.startswith("#")][1:]  # after the header row
    assert csv_rows(result["epochs"]) == data
    assert len(data) == cli["epochs"] > 0
    # The summary, at the 6 significant digits the CLI prints.
    assert float("%.6g" % result["rms_horizontal_m"]) == cli["filtering"]["rms_horizontal_m"]
    assert float("%.6g" % result["smooth_rms_horizontal_m"]) == \
        cli["smoothing"]["rms_horizontal_m"]
    assert result["readings_used"] == cli["reading"]["used"]
    # The dict form of the same scenario gives the same bound.
    assert np.array_equal(tagnav.bound(SONG_TUNNEL, seed=3)["epochs"]["horizontal_m"],
                          result["epochs"]["horizontal_m"])


def test_dataset_bound_equals_the_cli_and_is_a_bound(tmp_path, song_drive):
    ds, directory = song_drive
    run_cli("bound", directory, "-o", tmp_path / "cli.csv")
    result = tagnav.bound(ds)
    lines = (tmp_path / "cli.csv").read_text().splitlines()
    assert csv_rows(result["epochs"]) == [l for l in lines if not l.startswith("#")][1:]
    e = result["epochs"]
    assert np.all(e["horizontal_m"] > 0)
    # Smoothing uses the whole drive: never worse than filtering (to round-off).
    assert np.all(e["smooth_horizontal_m"] <= e["horizontal_m"] * (1 + 1e-9))
    # Fewer sensors, less information: without the RSSI readings the bound is looser.
    blind = tagnav.bound(ds, use_rfid=False)
    assert blind["rms_horizontal_m"] > result["rms_horizontal_m"]


def test_bad_options_raise():
    with pytest.raises(tagnav.Error, match="no_such_option: unknown option"):
        tagnav.bound(SONG_TUNNEL, no_such_option=1)
    with pytest.raises(tagnav.Error, match="epoch_interval_s"):
        tagnav.bound(SONG_TUNNEL, epoch_interval_s=-1)
