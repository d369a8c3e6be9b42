#!/usr/bin/env python3
"""Compare two methods or variants of one `tagnav benchmark` run by run: how many runs
changed, how many got better or worse, the RMS sums of the changed runs on both sides, and
the fixes gained and lost. This is the protocol by which every default change of `tight` is
measured (docs/methods/tight.md; docs/accuracy.md "Protocol").

    tagnav benchmark --methods tight --variant e5=tight:e5.yaml --presets all \\
        --seeds 101 102 103 --no-bound -o DIR
    scripts/compare_runs.py DIR tight e5                # totals
    scripts/compare_runs.py DIR tight e5 --by-preset    # one line per preset
    scripts/compare_runs.py DIR tight e5 --runs 0.2     # every run that moved by >= 0.2 m

A run "changed" when its RMS moved by at least --threshold (default 0.0005 m, below the
tables' printed digits) or when one side has a fix and the other has none. The sums are over
the changed runs that have a fix on both sides. Standard library only; it reads
DIR/benchmark_runs.csv.
"""
import argparse
import collections
import csv
import math
import os
import sys


def read_runs(directory, method):
    path = os.path.join(directory, "benchmark_runs.csv")
    try:
        rows = list(csv.DictReader(open(path, newline="")))
    except OSError as error:
        sys.exit(f"compare_runs: {path}: {error.strerror}")
    if rows and not {"preset", "method", "seed", "rms_m"} <= rows[0].keys():
        sys.exit(f"compare_runs: {path}: expected columns preset, method, seed, rms_m")
    runs = {}
    for row in rows:
        if row["method"] != method:
            continue
        try:
            rms = float(row["rms_m"])
        except ValueError:
            rms = math.nan
        runs[(row["preset"], int(row["seed"]))] = rms if math.isfinite(rms) else None
    if not runs:
        methods = sorted({row["method"] for row in rows})
        sys.exit(f"compare_runs: {path}: no runs of '{method}' (methods: {', '.join(methods)})")
    return runs


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", help="the output directory of tagnav benchmark -o")
    parser.add_argument("a", help="the method or variant label compared against")
    parser.add_argument("b", help="the method or variant label compared")
    parser.add_argument("--by-preset", action="store_true", help="one line per preset")
    parser.add_argument("--threshold", type=float, default=0.0005,
                        help="smallest RMS change that counts [m] (default 0.0005)")
    parser.add_argument("--runs", type=float, metavar="M",
                        help="list every run whose RMS moved by at least M metres or whose fix "
                             "was gained or lost")
    args = parser.parse_args()
    a = read_runs(args.directory, args.a)
    b = read_runs(args.directory, args.b)
    common = sorted(a.keys() & b.keys())
    if not common:
        sys.exit(f"compare_runs: {args.a} and {args.b} share no (preset, seed)")
    # changed, better, worse, sum a, sum b, lost, gained
    stats = collections.defaultdict(lambda: [0, 0, 0, 0.0, 0.0, 0, 0])
    for key in common:
        rms_a, rms_b = a[key], b[key]
        s = stats[key[0] if args.by_preset else "all"]
        if rms_a is None and rms_b is None:
            continue
        if rms_a is None or rms_b is None:
            s[0] += 1
            s[6 if rms_a is None else 5] += 1
        elif abs(rms_a - rms_b) >= args.threshold:
            s[0] += 1
            s[1 if rms_b < rms_a else 2] += 1
            s[3] += rms_a
            s[4] += rms_b
        if args.runs is not None:
            moved = (rms_a is None) != (rms_b is None) or (
                rms_a is not None and abs(rms_a - rms_b) >= args.runs)
            if moved:
                show = lambda v: "no fix" if v is None else f"{v:.3f}"
                print(f"  {key[0]} seed {key[1]}: {show(rms_a)} -> {show(rms_b)}")
    print(f"{args.a} -> {args.b} over {len(common)} runs")
    for name, s in sorted(stats.items()):
        print(f"{name:44s} changed {s[0]:4d}  better {s[1]:4d}  worse {s[2]:4d}  "
              f"RMS sum {s[3]:8.2f} -> {s[4]:8.2f} m  fixes lost {s[5]}  gained {s[6]}")


if __name__ == "__main__":
    main()
