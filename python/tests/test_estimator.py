"""tagnav.Estimator: streaming, equal to `locate` over the same events and to --follow."""

import numpy as np
import pytest

import tagnav
from conftest import SONG_CONFIG, assert_arrays_identical, run_cli


def follow_lines(ds):
    """The dataset's events as --follow lines in stream order (ties: imu, wheel, compass, rfid)."""
    events = []
    for order, (kind, records, columns) in enumerate([
        ("imu", ds.imu, ("ax", "ay", "az", "gx", "gy", "gz")),
        ("wheel", ds.wheel, ("speed",)),
        ("compass", ds.compass, ("yaw",)),
        ("rfid", ds.rfid, ("antenna", "tag_id", "rssi")),
    ]):
        for index, row in enumerate(records):
            values = ",".join(repr(row[c].item()) for c in columns)  # repr: exact round trip
            events.append((row["t"], order, index, f"{kind},{row['t'].item()!r},{values}"))
    events.sort(key=lambda e: e[:3])
    return [e[3] for e in events]


@pytest.mark.parametrize("method", ["fukf", "rfid-ekf"])
def test_feed_many_equals_locate(song_drive, method):
    ds, _ = song_drive
    estimator = tagnav.Estimator(method, ds, config=SONG_CONFIG)
    first = estimator.feed_many(ds)
    last = estimator.finish()
    assert len(first) + len(last) == len(estimator.estimates())
    assert_arrays_identical(estimator.estimates(), tagnav.locate(ds, method, SONG_CONFIG).estimates)
    assert estimator.summary()["events_total"] == len(ds.imu) + len(ds.wheel) + len(ds.compass) + len(ds.rfid)


def test_events_one_by_one_equal_the_cli_follow(tmp_path, song_drive):
    ds, directory = song_drive
    lines = follow_lines(ds)
    config = tmp_path / "config.yaml"
    config.write_text("ranging: {r1: 170, exponent: 8.5}\n")
    run_cli("locate", directory, "--method", "fusion-ekf", "--config", config, "--follow",
            "-o", tmp_path / "cli.csv", stdin="\n".join(lines) + "\n")
    estimator = tagnav.Estimator("fusion-ekf", ds, config=config)
    fed = []
    for line in lines[: len(lines) // 2]:  # half as text lines ...
        fed.append(estimator.feed(line))
    for line in lines[len(lines) // 2:]:  # ... half as tuples
        kind, *values = line.split(",")
        numbers = [int(v) if kind == "rfid" and i in (1, 2) else float(v)
                   for i, v in enumerate(values)]
        fed.append(estimator.feed((kind, *numbers)))
    fed.append(estimator.finish())
    tagnav.write_estimates(estimator.estimates(), str(tmp_path / "py.csv"))
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert sum(len(f) for f in fed) == len(estimator.estimates()) > 0


def test_feed_many_takes_a_dict_of_arrays_in_chunks(song_drive):
    ds, _ = song_drive
    whole = tagnav.Estimator("fukf", ds, config=SONG_CONFIG)
    whole.feed_many(ds)
    whole.finish()
    chunked = tagnav.Estimator("fukf", ds.copy(), config=SONG_CONFIG)
    split = 10.0  # [s]: each sensor's records before, then after
    for part in (lambda a: a[a["t"] < split], lambda a: a[a["t"] >= split]):
        chunked.feed_many({k: part(getattr(ds, k)) for k in ("imu", "wheel", "compass", "rfid")})
    chunked.finish()
    assert_arrays_identical(chunked.estimates(), whole.estimates())


def test_bad_and_late_events_raise_and_are_counted(song_drive):
    ds, _ = song_drive
    estimator = tagnav.Estimator("fukf", ds, config=SONG_CONFIG)
    estimator.feed(("imu", 1.0, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0))
    with pytest.raises(tagnav.Error, match="<event 2>:2"):
        estimator.feed("imu,1.5,not-a-number,0,9.81,0,0,0")
    with pytest.raises(tagnav.Error, match="goes back in time"):
        estimator.feed(("wheel", 0.5, 3.0))
    with pytest.raises(tagnav.Error, match="unknown sensor 'gps'"):
        estimator.feed(("gps", 2.0, 1.0))
    # The limits `validate` applies to files apply to fed events too (io::StreamGuard, as in
    # --follow): a gyro of 1e6 rad/s never reaches the method.
    with pytest.raises(tagnav.Error, match="gx.*outside"):
        estimator.feed(("imu", 1.6, 0.0, 0.0, 9.81, 1e6, 0.0, 0.0))
    # A timestamp far ahead is refused, not adopted as the clock.
    with pytest.raises(tagnav.Error, match="s ahead of the last event"):
        estimator.feed(("wheel", 9.0e9, 8.0))
    assert len(estimator.feed("# a comment line")) == 0
    summary = estimator.summary()
    assert summary["rejected"]["malformed line"] == 2
    assert summary["rejected"]["timestamp goes back in time"] == 1
    assert summary["rejected"]["time jump beyond --max-time-jump"] == 1
    assert sum(summary["rejected"].values()) == 5
    assert summary["events_total"] == 7
    estimator.feed(("imu", 2.0, 0.0, 0.0, 9.81, 0.0, 0.0, 0.0))  # still usable
    # Every kind of the --follow lines is a tuple too (ranges, GNSS, odometry).
    estimator.feed(("odometry", 2.1, 5.0, 0.01))
    with pytest.raises(tagnav.Error, match="'odometry' needs 3 values"):
        estimator.feed(("odometry", 2.2, 5.0))
    with pytest.raises(tagnav.Error, match="no-such"):
        tagnav.Estimator("no-such", ds)


def test_estimates_have_lanes_on_a_road(song_drive):
    ds, _ = song_drive
    estimator = tagnav.Estimator("fusion-ekf", ds, config=SONG_CONFIG)
    estimator.feed_many(ds)
    lanes = estimator.estimates()["lane"]
    assert len(lanes) > 0 and np.all((lanes >= 0) & (lanes < 2))
