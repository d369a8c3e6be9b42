#!/usr/bin/env python3
"""tagnav.locate from Python against `tagnav locate` on the 1-hour drive of
bench/locate_bench.cpp (docs/performance.md, "Python"): the same parse + run + write of
estimates.csv, timed as wall time, medians over repetitions, methods interleaved.

    PYTHONPATH=build/release/python /usr/bin/python3 python/bench/locate_vs_cli.py \
        --cli build/release/apps/tagnav/tagnav --dataset /tmp/hour_drive -n 5

The drive is simulated once into --dataset when that directory has no dataset.yaml. The
outputs are also compared: Python's estimates.csv must equal the CLI's byte for byte.
"""

import argparse
import json
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import tagnav

# bench/locate_bench.cpp's kScenario and kConfig.
HOUR_DRIVE = {
    "name": "locate_bench_song_1h", "seed": 1, "profile": "song",
    "road": {"shape": "straight", "length_m": 18100, "lanes": 2, "lane_width_m": 3.0,
             "tunnel_height_m": 5.0},
    "tags": {"layout": "walls", "spacing_m": 6, "start_station_m": 15, "end_station_m": 18085},
    "vehicle": {"length_m": 4.3, "width_m": 1.7, "antennas": "centre"},
    "channel": {"profile": "song"}, "sensors": {"profile": "song"},
    "motion": {"start_station_m": 2, "start_lane": 0, "initial_speed_kmh": 18,
               "duration_s": 3600, "speed": [{"kind": "constant", "duration_s": 3600}]},
}
CONFIG = {"ranging": {"r1": 170, "exponent": 8.5}}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", required=True, help="the tagnav CLI to compare with")
    parser.add_argument("--dataset", default="/tmp/hour_drive", help="the 1-hour drive")
    parser.add_argument("--methods", default="fukf,fusion-ekf,rfid-ekf,dr")
    parser.add_argument("-n", "--repetitions", type=int, default=5)
    args = parser.parse_args()

    dataset = pathlib.Path(args.dataset)
    if not (dataset / "dataset.yaml").exists():
        print(f"simulating the 1-hour drive into {dataset} ...", file=sys.stderr)
        tagnav.simulate(HOUR_DRIVE).write(str(dataset))
    work = pathlib.Path(tempfile.mkdtemp(prefix="tagnav_py_bench_"))
    config = work / "config.yaml"
    config.write_text(json.dumps(CONFIG))

    results = {}
    for method in args.methods.split(","):
        results[method] = {"cli": [], "python": [], "cli_cpu": [], "python_cpu": []}
    for _ in range(args.repetitions):
        for method in results:
            cli_out, py_out = work / f"{method}_cli.csv", work / f"{method}_py.csv"
            children = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run([args.cli, "--quiet", "locate", str(dataset), "--method", method,
                            "--config", str(config), "-o", str(cli_out)], check=True,
                           capture_output=True)
            results[method]["cli"].append(time.perf_counter() - start)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            results[method]["cli_cpu"].append(after.ru_utime + after.ru_stime
                                              - children.ru_utime - children.ru_stime)
            cpu = time.process_time()  # all threads of this process (imu.csv has its own)
            start = time.perf_counter()
            run = tagnav.locate(tagnav.read_dataset(dataset), method, config=CONFIG)
            run.write_csv(py_out)
            results[method]["python"].append(time.perf_counter() - start)
            results[method]["python_cpu"].append(time.process_time() - cpu)
            if cli_out.read_bytes() != py_out.read_bytes():
                raise SystemExit(f"{method}: Python's estimates differ from the CLI's")

    print(f"medians of {args.repetitions}, parse + run + write of estimates.csv [s]; "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"{'method':<12}{'CLI wall':>10}{'Py wall':>10}{'ratio':>7}"
          f"{'CLI CPU':>10}{'Py CPU':>10}{'ratio':>7}")
    for method, times in results.items():
        m = {key: statistics.median(values) for key, values in times.items()}
        print(f"{method:<12}{m['cli']:>10.3f}{m['python']:>10.3f}{m['python'] / m['cli']:>7.3f}"
              f"{m['cli_cpu']:>10.3f}{m['python_cpu']:>10.3f}"
              f"{m['python_cpu'] / m['cli_cpu']:>7.3f}")
    for path in work.iterdir():
        path.unlink()
    work.rmdir()


if __name__ == "__main__":
    main()
