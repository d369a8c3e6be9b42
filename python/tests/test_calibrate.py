"""tagnav.calibrate / RangingModel: the fits of `tagnav calibrate`, vectorised distance()."""

import json

import numpy as np
import pytest

import tagnav
from conftest import RANGING_DATA, cli_errors, run_cli


@pytest.mark.parametrize("model", ["lssvm", "log-distance", "free-space"])
def test_model_file_equals_the_cli(tmp_path, model):
    samples_file = RANGING_DATA / "lab_samples.csv"
    cli = json.loads(run_cli("calibrate", samples_file, "--model", model, "-o",
                             tmp_path / "cli.txt", "--json").stdout)
    samples = tagnav.read_samples(samples_file)
    fitted = tagnav.calibrate(samples["distance"], samples["rssi"], model=model,
                              tag_id=samples["tag_id"])
    fitted.save(str(tmp_path / "py.txt"))
    assert (tmp_path / "py.txt").read_bytes() == (tmp_path / "cli.txt").read_bytes()
    assert fitted.name == cli["model"]
    assert fitted.fit["samples"] == cli["samples"]
    # The CLI's --json prints 6 significant digits: compare at that precision.
    printed = float(f"{fitted.fit['training']['distance_error_m']['rms']:.6g}")
    assert printed == cli["training"]["distance_error_m"]["rms"]
    loaded = tagnav.RangingModel.load(str(tmp_path / "cli.txt"))
    rssi = samples["rssi"]
    np.testing.assert_array_equal(loaded.distance(rssi), fitted.distance(rssi))


def test_distance_is_vectorised_and_keeps_the_shape():
    samples = tagnav.read_samples(RANGING_DATA / "lab_samples.csv")
    model = tagnav.calibrate(samples["distance"], samples["rssi"], model="log-distance")
    grid = np.linspace(samples["rssi"].min(), samples["rssi"].max(), 12).reshape(3, 4)
    d = model.distance(grid)
    assert d.shape == (3, 4)
    assert d[0, 0] == model.distance(grid[0, 0])  # a scalar gives the same number
    assert np.all(d > 0)
    # Stronger signal, shorter distance (log-distance is monotonic).
    assert np.all(np.diff(model.distance(np.sort(grid.ravel()))) < 0)
    # expected_rssi is the inverse of distance for the log-distance model.
    np.testing.assert_allclose(model.expected_rssi(d), grid, rtol=0, atol=1e-9)
    assert model.sigma_distance(grid).shape == (3, 4)
    assert model.in_calibrated_range(grid).dtype == bool


def test_unusable_samples_raise_the_cli_text(tmp_path):
    bad = RANGING_DATA / "bad_same_rssi.csv"
    cli = run_cli("calibrate", bad, "--model", "lssvm", "-o", tmp_path / "m.txt", check=False)
    assert cli.returncode == 1
    with pytest.raises(tagnav.Error) as raised:
        tagnav.read_samples(bad)
    assert str(raised.value).split("\n") == cli_errors(cli)
    with pytest.raises(tagnav.Error, match="3 samples|at least"):
        tagnav.calibrate([1.0, 2.0], [-60.0, -65.0])
    with pytest.raises(tagnav.Error, match="unknown|model"):
        tagnav.calibrate([1.0, 2.0, 3.0], [-60.0, -65.0, -70.0], model="banana")
