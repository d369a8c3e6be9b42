"""tagnav: lane-level vehicle positioning from roadside RFID tags and in-vehicle sensors.

The Python face of the tagnav C++ library (docs/python.md). Datasets, estimates and metrics
come and go as numpy arrays; results are those of the ``tagnav`` CLI bit for bit.

    import tagnav
    ds = tagnav.simulate("scenarios/togashi_back_0p5.yaml", seed=1)
    run = tagnav.locate(ds, "fusion-ekf", config={"sigma_range": 1.5})
    print(tagnav.evaluate(ds, run.estimates)["horizontal_m"]["rms"])

Errors in user input raise :class:`tagnav.Error` (a ``ValueError``) whose text is the CLI's
``file:line: field: message``.
"""

import json as _json
import os as _os

import numpy as _np

from . import _tagnav
from ._tagnav import (  # noqa: F401  (re-exported)
    Dataset,
    Error,
    InternalError,
    RangingModel,
    estimates_dtype,
    method_names,
    read_estimates,
    read_samples,
    write_estimates,
)

__version__ = _tagnav.__version__

__all__ = [
    "Dataset",
    "Error",
    "Estimator",
    "InternalError",
    "LocateResult",
    "RangingModel",
    "bound",
    "calibrate",
    "estimates_dtype",
    "evaluate",
    "locate",
    "method_names",
    "read_dataset",
    "read_estimates",
    "read_samples",
    "simulate",
    "write_dataset",
    "write_estimates",
]


def _json_default(value):
    # numpy scalars and arrays inside a scenario / config dict
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not a number, string, list or dict")


def _config_arguments(config, name):
    """(text, source, is_file) of a configuration given as None, a dict or a YAML file path."""
    if config is None:
        return "", name, False
    if isinstance(config, dict):
        return _json.dumps(config, default=_json_default), name, False
    if isinstance(config, (str, _os.PathLike)):
        return _os.fspath(config), _os.fspath(config), True
    raise TypeError(f"{name}: expected None, a dict or the path of a YAML file")


def _ranging_model(ranging):
    if ranging is None or isinstance(ranging, RangingModel):
        return ranging
    if isinstance(ranging, (str, _os.PathLike)):
        return RangingModel.load(_os.fspath(ranging))
    raise TypeError("ranging: expected None, a RangingModel or the path of a model file")


def _dataset(dataset):
    if isinstance(dataset, Dataset):
        return dataset
    if isinstance(dataset, (str, _os.PathLike)):
        return Dataset.read(_os.fspath(dataset))
    raise TypeError("dataset: expected a tagnav.Dataset or the path of a dataset directory")


def read_dataset(path):
    """Reads a dataset directory (docs/dataset-format.md) into a :class:`Dataset`.

    Raises :class:`Error` listing every problem (file:line: field: message), as
    ``tagnav validate`` reports them.
    """
    return Dataset.read(_os.fspath(path))


def write_dataset(dataset, path):
    """Writes ``dataset`` as a dataset directory; the files equal ``tagnav simulate``'s."""
    dataset.write(_os.fspath(path))


def simulate(scenario, seed=None):
    """Simulates a drive: ``scenario`` is a scenario YAML file (docs/scenarios.md) or a dict
    with the same keys. ``seed`` defaults to the scenario's own. Returns a :class:`Dataset`
    equal to what ``tagnav simulate SCENARIO --seed SEED`` writes."""
    if isinstance(scenario, dict):
        text = _json.dumps(scenario, default=_json_default)
        return _tagnav._simulate_text(text, "<scenario dict>", seed)
    if isinstance(scenario, (str, _os.PathLike)):
        return _tagnav._simulate_file(_os.fspath(scenario), seed)
    raise TypeError("scenario: expected the path of a scenario file or a dict")


class LocateResult:
    """What :func:`locate` returns: ``estimates`` (structured array, the columns of
    estimates.csv, NaN = absent, lane -1 = none) and ``summary`` (dict, as
    ``tagnav locate --json``: events used / ignored / rejected, wall time)."""

    __slots__ = ("estimates", "summary")

    def __init__(self, estimates, summary):
        self.estimates = estimates
        self.summary = summary

    @property
    def method(self):
        return self.summary["method"]

    def write_csv(self, path):
        """Writes the estimates as estimates.csv (byte-identical to ``tagnav locate -o``)."""
        write_estimates(self.estimates, _os.fspath(path))

    def __repr__(self):
        return f"<tagnav.LocateResult {self.method}: {len(self.estimates)} estimates>"

    def __iter__(self):  # estimates, summary = tagnav.locate(...)
        return iter((self.estimates, self.summary))


def locate(dataset, method, config=None, ranging=None):
    """Runs one method over a dataset, as ``tagnav locate DIR --method METHOD``.

    dataset: a :class:`Dataset` or a dataset directory. method: one of :func:`method_names`.
    config: None (defaults), a dict of the method's options (docs/methods/<method>.md) or a
    YAML file (``--config``). ranging: None (the method's default model), a
    :class:`RangingModel` or a model file (``--ranging``). Returns a :class:`LocateResult`.
    """
    text, source, is_file = _config_arguments(config, "<config dict>")
    estimates, summary = _tagnav._locate(
        _dataset(dataset), method, text, source, is_file, _ranging_model(ranging)
    )
    return LocateResult(estimates, summary)


def evaluate(
    dataset,
    estimates,
    exclude_ends=False,
    window=None,
    expected_interval_s=0.0,
    max_truth_gap_s=1.0,
    efficiency=True,
    bound=None,
):
    """Scores estimates against the dataset's ground truth, as ``tagnav evaluate --json``.

    estimates: a :class:`LocateResult`, a structured array or mapping with the columns of
    estimates.csv (t, x, y required), or an estimates.csv path. exclude_ends: drop the first and
    last estimate (T §IV-A); window: (t0, t1) [s] (S: 7-68 s). Returns the metrics dict of
    ``--json`` plus ``per_epoch`` (dict of arrays: t, horizontal_m, lateral_m, along_m,
    speed_error_mps, yaw_error_rad, lane, lane_true, signals_used, nees; NaN = not available),
    ``cdf`` (error_m, fraction) and ``consistency`` (NEES, 95 % coverage; None without
    covariance). ``efficiency`` (RMS / PCRB, docs/bound.md) is computed as
    the CLI does: against ``bound`` (a ``tagnav bound -o`` CSV, ``--bound``) when given,
    else against the bound of the dataset with its defaults; ``efficiency=False`` (the CLI's
    ``--no-bound``) or a build without the bound module gives None.
    """
    source = "estimates"
    if isinstance(estimates, LocateResult):
        estimates = estimates.estimates
    elif isinstance(estimates, (str, _os.PathLike)):
        source = _os.fspath(estimates)
        estimates = read_estimates(source)
    return _tagnav._evaluate(
        _dataset(dataset),
        estimates,
        source,
        bool(exclude_ends),
        None if window is None else (float(window[0]), float(window[1])),
        float(expected_interval_s),
        float(max_truth_gap_s),
        bool(efficiency),
        None if bound is None else _os.fspath(bound),
    )


class Estimator:
    """A streaming estimator, for a car or a notebook (``tagnav locate --follow``).

        est = tagnav.Estimator("fukf", site, config={...})
        new = est.feed(("imu", t, ax, ay, az, gx, gy, gz))   # or a --follow text line
        new = est.feed_many({"imu": imu_array, "rfid": rfid_array})   # or a Dataset
        est.finish(); all_estimates = est.estimates(); est.summary()

    site: a :class:`Dataset` (or a dataset directory) supplying dataset.yaml's contents and
    the tags; its records are not fed. feed() and feed_many() return the estimates produced
    by that call (structured array, lanes recognised when the dataset has a road). Every
    event passes the gate of ``--follow``: the plausibility limits of ``validate``, time
    order and a maximum forward jump of max_time_jump_s seconds. An event that is malformed
    or refused raises :class:`Error` from feed() and is counted as rejected in summary(), as
    ``--follow`` counts it; feed_many() skips and counts such events without raising.
    """

    def __init__(self, method, site, config=None, ranging=None, max_time_jump_s=10.0):
        text, source, is_file = _config_arguments(config, "<config dict>")
        self._core = _tagnav._Estimator(
            method,
            _dataset(site),
            text,
            source,
            is_file,
            _ranging_model(ranging),
            float(max_time_jump_s),
        )

    @property
    def name(self):
        return self._core.name

    def feed(self, event):
        """One event: a tuple ("imu", t, ax, ay, az, gx, gy, gz) | ("wheel", t, speed) |
        ("compass", t, yaw) | ("rfid", t, antenna, tag_id, rssi) | ("odometry", t, speed,
        yaw_rate) | ("range", ...) | ("gnss", ...) | ("gnss_wgs84", t, lat, lon, h, sigma_h_m,
        sigma_v_m, speed_mps, course_rad) (about the dataset's origin; "" for an empty
        field), the fields of the --follow line of that
        kind (io/event_line.hpp), or that comma-separated line itself. Returns the new
        estimates."""
        return self._core.feed(event)

    def feed_many(self, arrays):
        """Many events: a :class:`Dataset` or a dict {"imu"|"wheel"|"compass"|"rfid"|
        "ranges"|"gnss"|"odometry": array or dict of columns}, each sorted by time; merged in
        time order (ties: imu, odometry, wheel, compass, gnss, range, rfid) as ``locate``
        feeds a dataset. Returns the new estimates."""
        return self._core.feed_many(arrays)

    def finish(self):
        """End of input: flushes a pending epoch; returns its estimates."""
        return self._core.finish()

    def estimates(self):
        """Every estimate so far (structured array)."""
        return self._core.estimates()

    def summary(self):
        """Events used / ignored / rejected so far (dict, as ``locate --json``)."""
        return self._core.summary()


def calibrate(distance, rssi, model="lssvm", tag_id=None, r1=None, prototypes=None):
    """Fits a ranging model to (distance [m], RSSI) samples, as ``tagnav calibrate``.

    model: "free-space" (T eq. 1), "log-distance", "lssvm" (S eq. 1-9) or "lssvm-fixed-size"
    (also chosen for "lssvm" above 6000 samples or with ``prototypes``). r1: free-space's
    fixed RSSI at 1 m. Returns the :class:`RangingModel` (``.distance(rssi)`` takes arrays);
    its ``fit`` attribute holds the fit summary and training statistics (dict).
    """
    fitted, summary = _tagnav._calibrate(
        _np.asarray(distance, dtype=float),
        _np.asarray(rssi, dtype=float),
        None if tag_id is None else _np.asarray(tag_id, dtype=_np.int64),
        model,
        None if r1 is None else float(r1),
        None if prototypes is None else int(prototypes),
    )
    fitted.fit = summary
    return fitted


def bound(data, config=None, seed=None, **options):
    """The posterior Cramér-Rao bound of a drive (docs/bound.md), as ``tagnav bound``.

    data: a :class:`Dataset` or dataset directory (the channel then takes the dataset-only
    defaults of docs/bound.md), or a scenario file / dict, simulated with ``seed`` (default:
    its own) and bounded with the scenario's own channel and sensors. config: a YAML file with
    ``channel:`` / ``sensors:`` maps overriding them (``--config``). options: the fields of
    ``bound::BoundOptions`` (epoch_interval_s, batch_s, summary_start_s, summary_end_s,
    use_rfid, use_imu, use_wheel, use_compass, use_gnss, ...). Returns a dict: ``epochs``
    (arrays t, along_m, cross_m, horizontal_m, smooth_*, speed_mps, yaw_rad, readings: 1-sigma
    bounds), the RMS summaries (rms_horizontal_m, smooth_rms_horizontal_m, ...) and the counts
    (readings_used, readings_skipped, gnss_fixes_used).
    """
    if not hasattr(_tagnav, "_bound"):
        raise NotImplementedError("this build of tagnav has no bound module")
    dataset, scenario, source, is_file = None, None, "", False
    if isinstance(data, Dataset):
        dataset = data
    elif isinstance(data, dict):
        scenario, source = _json.dumps(data, default=_json_default), "<scenario dict>"
    elif isinstance(data, (str, _os.PathLike)) and _os.path.isdir(data):
        dataset = Dataset.read(_os.fspath(data))
    elif isinstance(data, (str, _os.PathLike)):
        scenario, source, is_file = _os.fspath(data), _os.fspath(data), True
    else:
        raise TypeError("data: expected a Dataset, a dataset directory, a scenario file or dict")
    return _tagnav._bound(
        dataset, scenario, source, is_file, seed,
        None if config is None else _os.fspath(config), options,
    )
