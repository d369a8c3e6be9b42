"""Dataset format version 2 in Python: ranges, gnss and odometry records (docs/python.md)."""

import io

import numpy as np
import pytest

import tagnav
from conftest import SONG_CONFIG, SOURCE_DIR, assert_arrays_identical, assert_same_files

UWB_ROBOT = SOURCE_DIR / "tests" / "data" / "uwb_robot"  # ranges.csv + odometry.csv, no rfid/imu
GNSS_OUTAGE = SOURCE_DIR / "tests" / "data" / "gnss_outage"  # gnss.csv with an outage + rfid/imu
# gnss_outage is on Song's 0-255 RSSI scale: the estimators need a ranging model for it.


def read_csv(path):
    """A CSV with a header row (no comment lines in these files) as a structured array; an
    empty cell reads as NaN."""
    return np.genfromtxt(io.StringIO(path.read_text()), delimiter=",", names=True)


def test_ranges_and_odometry_are_read_only_views_of_the_csv_rows():
    ds = tagnav.read_dataset(UWB_ROBOT)
    ranges = read_csv(UWB_ROBOT / "ranges.csv")
    assert ds.ranges.dtype.names == ("t", "antenna", "tag_id", "range_m", "range_sigma_m")
    assert ds.ranges.shape == (len(ranges),) == (1563,)
    for name in ("t", "range_m", "range_sigma_m"):
        np.testing.assert_array_equal(ds.ranges[name], ranges[name])
    np.testing.assert_array_equal(ds.ranges["antenna"], ranges["antenna"].astype(int))
    np.testing.assert_array_equal(ds.ranges["tag_id"], ranges["tag_id"].astype(np.uint64))
    # the first row, spelled out: 0,0,1,5.1296879982061885,0.1
    first = ds.ranges[0]
    assert (first["t"], first["antenna"], first["tag_id"]) == (0.0, 0, 1)
    assert first["range_m"] == 5.1296879982061885 and first["range_sigma_m"] == 0.1

    odometry = read_csv(UWB_ROBOT / "odometry.csv")
    assert ds.odometry.dtype.names == ("t", "speed_mps", "yaw_rate_rad_s")
    assert ds.odometry.shape == (len(odometry),) == (803,)
    for name in ds.odometry.dtype.names:
        np.testing.assert_array_equal(ds.odometry[name], odometry[name])
    assert ds.odometry[1]["speed_mps"] == 0.9865170586028055

    for view in (ds.ranges, ds.odometry):
        assert not view.flags.owndata and not view.flags.writeable
    assert len(ds.gnss) == 0 and ds.gnss.dtype.names[0] == "t"
    assert len(ds.rfid) == 0 and len(ds.imu) == 0
    assert ds.meta["format_version"] == 2
    assert ds.meta["sensors"]["ranges"] == {"present": True, "rate_hz": 10.0, "noise_sigma": 0.1}
    assert ds.meta["sensors"]["odometry"]["present"]
    assert not ds.meta["sensors"]["gnss"]["present"]
    assert "1563 ranges, 803 odometry" in repr(ds)


def test_gnss_is_a_copy_with_nan_where_a_fix_has_no_value():
    ds = tagnav.read_dataset(GNSS_OUTAGE)
    gnss = read_csv(GNSS_OUTAGE / "gnss.csv")
    names = ("t", "x", "y", "z", "sigma_h_m", "sigma_v_m", "speed_mps", "course_rad")
    assert ds.gnss.dtype.names == names
    assert ds.gnss.shape == (len(gnss),) == (36,)
    for name in names:
        np.testing.assert_array_equal(ds.gnss[name], gnss[name])
    first = ds.gnss[0]
    assert first["x"] == 3.147830962647563 and first["z"] == -9.21747164322399
    assert first["sigma_h_m"] == 1.5 and first["sigma_v_m"] == 3.0
    assert first["course_rad"] == -0.012005087239041161
    assert not ds.gnss.flags.writeable  # a copy, but read-only like the views
    # the outage: no fix inside the 100 m tunnel, so the largest gap is far over the 0.5 s rate
    assert np.max(np.diff(ds.gnss["t"])) > 2.0
    assert ds.meta["sensors"]["gnss"]["present"]

    # A 2-D fix without speed/course: NaN in z, sigma_v_m, speed_mps, course_rad.
    two_d = tagnav.Dataset()
    two_d.gnss = {"t": [0.0, 1.0], "x": [1.0, 2.0], "y": [3.0, 4.0], "sigma_h_m": [2.0, 2.0]}
    for name in ("z", "sigma_v_m", "speed_mps", "course_rad"):
        assert np.isnan(two_d.gnss[name]).all(), name
    np.testing.assert_array_equal(two_d.gnss["y"], [3.0, 4.0])


@pytest.mark.parametrize("directory", [UWB_ROBOT, GNSS_OUTAGE], ids=["uwb_robot", "gnss_outage"])
def test_a_dataset_built_from_the_arrays_writes_the_same_files(tmp_path, directory):
    ds = tagnav.read_dataset(directory)
    built = tagnav.Dataset()
    built.meta = ds.meta
    built.tags = ds.tags
    for name in ("rfid", "imu", "wheel", "compass", "groundtruth", "odometry"):
        setattr(built, name, getattr(ds, name))
    # dicts of columns as well as structured arrays
    built.ranges = {name: ds.ranges[name] for name in ds.ranges.dtype.names}
    built.gnss = {name: ds.gnss[name] for name in ds.gnss.dtype.names}
    for name in ("ranges", "gnss", "odometry"):
        assert_arrays_identical(getattr(built, name), getattr(ds, name))
    # The test datasets are the simulator's write_dataset output: the same bytes again.
    built.write(tmp_path / "out")
    assert_same_files(tmp_path / "out", directory)


def test_optional_columns_may_be_left_out():
    ds = tagnav.Dataset()
    ds.ranges = {"t": [0.0, 0.1], "antenna": [0, 0], "tag_id": [1, 2], "range_m": [3.0, 4.0]}
    np.testing.assert_array_equal(ds.ranges["range_sigma_m"], [0.0, 0.0])  # 0 = not stated
    ds.ranges = {"t": [0.0], "antenna": [0], "tag_id": [1], "range_m": [3.0],
                 "range_sigma_m": [np.nan]}
    assert ds.ranges["range_sigma_m"][0] == 0.0  # NaN = not stated, as an empty cell
    ds.gnss = {"t": [0.0, 1.0], "x": [0.0, 1.0], "y": [0.0, 0.0], "z": [5.0, np.nan],
               "sigma_h_m": [1.0, 1.0], "sigma_v_m": [2.0, np.nan], "speed_mps": [np.nan, 1.0]}
    np.testing.assert_array_equal(ds.gnss["z"], [5.0, np.nan])
    np.testing.assert_array_equal(ds.gnss["speed_mps"], [np.nan, 1.0])
    assert np.isnan(ds.gnss["course_rad"]).all()


@pytest.mark.parametrize(
    "attribute, columns, message",
    [
        ("ranges", {"t": [0.0], "antenna": [0], "tag_id": [1]}, "range_m: missing column"),
        ("odometry", {"t": [0.0], "speed_mps": [1.0]}, "yaw_rate_rad_s: missing column"),
        ("odometry", {"t": [0.0, 1.0], "speed_mps": [1.0], "yaw_rate_rad_s": [0.0, 0.0]},
         "speed_mps"),
        ("gnss", {"t": [0.0], "x": [0.0], "y": [0.0]}, "sigma_h_m: missing column"),
        ("gnss", {"t": [0.0], "x": [0.0], "y": [0.0], "z": [1.0], "sigma_h_m": [1.0]},
         "gnss:1: sigma_v_m: missing value: a height needs its 1-sigma"),
        ("gnss", {"t": [0.0], "x": [0.0], "y": [0.0], "sigma_h_m": [1.0], "sigma_v_m": [1.0]},
         "gnss:1: z: missing value"),
    ],
)
def test_bad_columns_are_refused_naming_the_column(attribute, columns, message):
    ds = tagnav.read_dataset(UWB_ROBOT)
    before = getattr(ds, attribute).copy()
    with pytest.raises(tagnav.Error, match=message):
        setattr(ds, attribute, columns)
    assert_arrays_identical(getattr(ds, attribute), before)  # unchanged after a refusal


def test_assigned_records_reach_locate_like_the_read_ones():
    ds = tagnav.read_dataset(GNSS_OUTAGE)
    built = ds.copy()
    built.gnss = {name: ds.gnss[name] for name in ds.gnss.dtype.names}
    read_run = tagnav.locate(ds, "fusion-ekf", SONG_CONFIG)
    built_run = tagnav.locate(built, "fusion-ekf", SONG_CONFIG)
    assert len(read_run.estimates) > 0
    assert_arrays_identical(built_run.estimates, read_run.estimates)
    # assigned odometry rows are events of the run (fusion-ekf uses the speed as a wheel row
    # since the v2 inputs landed, so the estimates may move): two more events, all accounted
    built.odometry = {"t": [0.0, 0.5], "speed_mps": [10.0, 10.0], "yaw_rate_rad_s": [0.0, 0.0]}
    with_odometry = tagnav.locate(built, "fusion-ekf", SONG_CONFIG)
    assert with_odometry.summary["events_total"] == read_run.summary["events_total"] + 2


def test_feed_many_takes_the_version_2_records_as_locate_does():
    ds = tagnav.read_dataset(GNSS_OUTAGE)
    kinds = ("imu", "wheel", "compass", "rfid", "gnss")
    estimator = tagnav.Estimator("fusion-ekf", ds, config=SONG_CONFIG)
    estimator.feed_many({kind: getattr(ds, kind) for kind in kinds})
    estimator.finish()
    assert_arrays_identical(estimator.estimates(), tagnav.locate(ds, "fusion-ekf", SONG_CONFIG).estimates)
    assert estimator.summary()["events_total"] == sum(len(getattr(ds, k)) for k in kinds)
    with pytest.raises(tagnav.Error, match="expected the keys imu, .*, odometry"):
        estimator.feed_many({"range": ds.gnss})


def test_a_position_only_groundtruth_gets_yaw_and_speed_derived(tmp_path):
    # A straight line at 2 m/s, heading 30 degrees from east: central differences are exact.
    heading, speed = np.radians(30.0), 2.0
    t = np.arange(0.0, 5.0, 0.1)
    track = {"t": t, "x": speed * t * np.cos(heading), "y": speed * t * np.sin(heading),
             "z": np.zeros_like(t)}
    ds = tagnav.read_dataset(UWB_ROBOT)
    ds.groundtruth = track
    rounding = 1e-9  # [m/s], [rad]: differences of positions of a few metres in doubles
    np.testing.assert_allclose(ds.groundtruth["speed"], speed, atol=rounding)
    np.testing.assert_allclose(ds.groundtruth["yaw"], heading, atol=rounding)
    np.testing.assert_array_equal(ds.groundtruth["lane"], -1)  # no lane column: unknown
    # write() leaves the derived columns out again, and reading derives the same values
    ds.write(tmp_path / "out")
    header = (tmp_path / "out" / "groundtruth.csv").read_text().splitlines()[0]
    assert header == "t,x,y,z,lane"
    back = tagnav.read_dataset(tmp_path / "out")
    assert_arrays_identical(back.groundtruth, ds.groundtruth)
    with pytest.raises(tagnav.Error, match="groundtruth:2: t: expected strictly increasing"):
        ds.groundtruth = {"t": [1.0, 1.0], "x": [0.0, 1.0], "y": [0.0, 0.0], "z": [0.0, 0.0]}
