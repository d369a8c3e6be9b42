"""Shared fixtures of the tagnav Python tests (run by CTest: python/CMakeLists.txt sets
PYTHONPATH to the build tree's package, TAGNAV_CLI to the CLI built with it and
TAGNAV_SOURCE_DIR to the source tree)."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import tagnav

SOURCE_DIR = pathlib.Path(os.environ.get("TAGNAV_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
VALID_SMALL = SOURCE_DIR / "tests" / "data" / "valid_small"
FAULTY_SMALL = SOURCE_DIR / "tests" / "data" / "faulty_small"
RANGING_DATA = SOURCE_DIR / "tests" / "data" / "ranging"

# A 25 s drive in a Song-profile straight tunnel (S §6: walls tagged every 6 m, one roof
# antenna): short enough for a test, long enough for every method to produce estimates.
SONG_TUNNEL = {
    "name": "python_test_song_tunnel",
    "seed": 7,
    "profile": "song",
    "road": {"shape": "straight", "length_m": 200, "lanes": 2, "lane_width_m": 3.0,
             "tunnel_height_m": 5.0},
    "tags": {"layout": "walls", "spacing_m": 6, "start_station_m": 5, "end_station_m": 195},
    "vehicle": {"length_m": 4.3, "width_m": 1.7, "antennas": "centre"},
    "channel": {"profile": "song"},
    "sensors": {"profile": "song"},
    "motion": {"start_station_m": 2, "start_lane": 0, "initial_speed_kmh": 25,
               "duration_s": 25, "speed": [{"kind": "constant", "duration_s": 25}]},
}
# The estimators' log-distance fallback on Song's 0-255 scale (bench/locate_bench.cpp).
SONG_CONFIG = {"ranging": {"r1": 170, "exponent": 8.5}}


def cli_path():
    path = os.environ.get("TAGNAV_CLI")
    if not path:
        pytest.skip("TAGNAV_CLI not set (run through ctest)")
    return path


def run_cli(*args, check=True, stdin=None):
    """Runs the tagnav CLI; returns the CompletedProcess (text)."""
    result = subprocess.run([cli_path(), "--quiet", *map(str, args)], capture_output=True,
                            text=True, input=stdin)
    if check and result.returncode != 0:
        raise AssertionError(f"tagnav {' '.join(map(str, args))} failed:\n{result.stderr}")
    return result


def cli_errors(result):
    """The issue texts of a failed CLI run (stderr lines 'tagnav: error: ...')."""
    prefix = "tagnav: error: "
    return [line[len(prefix):] for line in result.stderr.splitlines() if line.startswith(prefix)]


def files_of(directory):
    return sorted(p.name for p in pathlib.Path(directory).iterdir())


def assert_same_files(a, b):
    assert files_of(a) == files_of(b)
    for name in files_of(a):
        assert (pathlib.Path(a) / name).read_bytes() == (pathlib.Path(b) / name).read_bytes(), name


def assert_arrays_identical(a, b):
    """Equal field by field and bit for bit (NaN where the other has NaN)."""
    assert a.dtype.names == b.dtype.names
    assert len(a) == len(b)
    for name in a.dtype.names:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        if x.dtype.kind == "f":
            assert np.array_equal(np.isnan(x), np.isnan(y)), name
            assert np.array_equal(x[~np.isnan(x)], y[~np.isnan(y)]), name
        else:
            assert np.array_equal(x, y), name


@pytest.fixture(scope="session")
def song_drive(tmp_path_factory):
    """(Dataset, directory written by the CLI) of SONG_TUNNEL."""
    directory = tmp_path_factory.mktemp("song_drive")
    scenario = directory / "scenario.json"
    import json

    scenario.write_text(json.dumps(SONG_TUNNEL))
    run_cli("simulate", scenario, "-o", directory / "dataset")
    return tagnav.read_dataset(directory / "dataset"), directory / "dataset"


@pytest.fixture(scope="session")
def togashi_drive(tmp_path_factory):
    """(Dataset, directory written by the CLI) of the T backstreet preset, tags every 2 m."""
    directory = tmp_path_factory.mktemp("togashi_drive") / "dataset"
    run_cli("simulate", SOURCE_DIR / "scenarios" / "togashi_back_2.yaml", "-o", directory)
    return tagnav.read_dataset(directory), directory
