"""tagnav.read_dataset / write_dataset / Dataset: records as zero-copy structured arrays."""

import io

import numpy as np
import pytest

import tagnav
from conftest import (FAULTY_SMALL, VALID_SMALL, assert_arrays_identical, assert_same_files,
                      cli_errors, run_cli)


def read_csv(path):
    """A CSV with a header row after any '#' comment lines, as a structured array."""
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return np.genfromtxt(io.StringIO("\n".join(lines)), delimiter=",", names=True)


def test_read_gives_the_csv_rows_as_structured_arrays():
    ds = tagnav.read_dataset(VALID_SMALL)
    rows = read_csv(VALID_SMALL / "rfid.csv")
    assert ds.rfid.dtype.names == ("t", "antenna", "tag_id", "rssi")
    assert len(ds.rfid) == len(rows) == 6
    np.testing.assert_array_equal(ds.rfid["t"], rows["t"])
    np.testing.assert_array_equal(ds.rfid["antenna"], rows["antenna"].astype(int))
    np.testing.assert_array_equal(ds.rfid["tag_id"], rows["tag_id"].astype(np.uint64))
    np.testing.assert_array_equal(ds.rfid["rssi"], rows["rssi"])
    imu = read_csv(VALID_SMALL / "imu.csv")
    for name in ("t", "ax", "ay", "az", "gx", "gy", "gz"):
        np.testing.assert_array_equal(ds.imu[name], imu[name])
    assert ds.groundtruth.dtype.names == ("t", "x", "y", "z", "yaw", "speed", "lane")
    tags = read_csv(VALID_SMALL / "tags.csv")
    assert len(ds.tags) == len(tags) == 4
    np.testing.assert_array_equal(ds.tags["x"], tags["x"])
    # r1 is optional per tag: NaN where tags.csv leaves it empty
    np.testing.assert_array_equal(np.isnan(ds.tags["r1"]), np.isnan(tags["r1"]))
    assert ds.meta["rssi_unit"] == "dbm"
    assert ds.meta["antennas"].shape == (2, 3)
    np.testing.assert_array_equal(ds.meta["antennas"][0], [1.5, 0.8, 1.2])
    assert ds.meta["road"]["lane_widths_m"] == [3.5, 3.5]


def test_record_arrays_are_read_only_views_that_outlive_replacement():
    ds = tagnav.read_dataset(VALID_SMALL)
    view = ds.imu
    # A view, not a copy: numpy did not allocate it, and it cannot be written.
    assert not view.flags.owndata
    assert not view.flags.writeable
    with pytest.raises(ValueError):
        view["ax"][0] = 1.0
    before = view["ax"].copy()
    changed = view.copy()
    changed["ax"] += 1.0
    ds.imu = changed  # copy on write: the old view keeps its snapshot
    np.testing.assert_array_equal(view["ax"], before)
    np.testing.assert_array_equal(ds.imu["ax"], before + 1.0)
    del ds
    np.testing.assert_array_equal(view["ax"], before)  # still valid after the dataset is gone


def test_write_read_round_trip_is_exact_and_deterministic(tmp_path, song_drive):
    ds, cli_directory = song_drive
    tagnav.write_dataset(ds, tmp_path / "a")
    # What the CLI's simulate wrote, the Python writer writes byte for byte.
    assert_same_files(tmp_path / "a", cli_directory)
    back = tagnav.read_dataset(tmp_path / "a")
    for name in ("rfid", "imu", "wheel", "compass", "groundtruth", "tags"):
        assert_arrays_identical(getattr(back, name), getattr(ds, name))


def test_a_dataset_built_from_arrays_and_meta_writes_the_same_files(tmp_path, song_drive):
    ds, cli_directory = song_drive
    built = tagnav.Dataset()
    built.meta = ds.meta
    built.tags = ds.tags
    # dicts of columns (pandas-like) are accepted as well as structured arrays
    built.rfid = {name: ds.rfid[name] for name in ds.rfid.dtype.names}
    built.imu = ds.imu
    built.wheel = ds.wheel
    built.compass = ds.compass
    built.groundtruth = ds.groundtruth
    built.write(str(tmp_path / "built"))
    assert_same_files(tmp_path / "built", cli_directory)


def test_bad_columns_raise_tagnav_error():
    ds = tagnav.Dataset()
    with pytest.raises(tagnav.Error, match="rfid: rssi: missing column"):
        ds.rfid = {"t": [0.0], "antenna": [0], "tag_id": [1]}
    with pytest.raises(tagnav.Error, match="has 1 rows, expected 2"):
        ds.wheel = {"t": [0.0, 1.0], "speed": [1.0]}
    with pytest.raises(tagnav.Error, match="meta: colour: unknown key"):
        ds.meta = {"colour": "red"}


def test_read_errors_carry_the_cli_text():
    with pytest.raises(tagnav.Error) as raised:
        tagnav.read_dataset(FAULTY_SMALL)
    issues = str(raised.value).split("\n")
    # `evaluate` reads the whole dataset, ground truth included, as read_dataset does
    # (`locate` leaves groundtruth.csv out).
    evaluated = run_cli("evaluate", FAULTY_SMALL, "/dev/null", check=False)
    assert issues == cli_errors(evaluated)
    assert len(raised.value.issues) == len(issues) > 1
    first = raised.value.issues[0]
    assert set(first) == {"file", "line", "field", "message"}
    assert first["file"].endswith(".csv") or first["file"].endswith(".yaml")
    assert isinstance(raised.value, ValueError)


def test_missing_directory_is_an_error():
    with pytest.raises(tagnav.Error):
        tagnav.read_dataset("/nonexistent/tagnav/dataset")
