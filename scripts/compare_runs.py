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


def moved(rms_a, rms_b, metres):
    """A fix gained or lost, or an RMS change of at least `metres`."""
    if (rms_a is None) != (rms_b is None):
        return True
    return rms_a is not None and abs(rms_a - rms_b) >= metres


def shown(rms):
    return "no fix" if rms is None else f"{rms:.3f}"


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
    stats = collections.defaultdict(collections.Counter)
    for key in common:
        rms_a, rms_b = a[key], b[key]
        s = stats[key[0] if args.by_preset else "all"]
        if rms_a is None and rms_b is None:
            continue
        if rms_a is None or rms_b is None:
            s["changed"] += 1
            s["gained" if rms_a is None else "lost"] += 1
        elif abs(rms_a - rms_b) >= args.threshold:
            s["changed"] += 1
            s["better" if rms_b < rms_a else "worse"] += 1
            s["sum_a"] += rms_a
            s["sum_b"] += rms_b
        if args.runs is not None and moved(rms_a, rms_b, args.runs):
            print(f"  {key[0]} seed {key[1]}: {shown(rms_a)} -> {shown(rms_b)}")
    print(f"{args.a} -> {args.b} over {len(common)} runs")
    for name, s in sorted(stats.items()):
        print(f"{name:44s} changed {s['changed']:4d}  better {s['better']:4d}  "
              f"worse {s['worse']:4d}  RMS sum {s['sum_a']:8.2f} -> {s['sum_b']:8.2f} m  "
              f"fixes lost {s['lost']}  gained {s['gained']}")

if __name__ == "__main__":
    main()
