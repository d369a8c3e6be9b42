#!/usr/bin/env python3
"""Split each method's error and reported covariance into the along-track and cross-track
axes of the true heading: mean error (bias), RMS error, RMS of the stated sigma and NEES per
axis (1 expected). Where `tagnav evaluate` says a method's 95 % coverage is low, this says on
which axis and whether the error is a bias or noise (docs/reliability.md section 3).

    tagnav demo --seed 2 -o d2
    scripts/consistency_axes.py d2/dataset d2/estimates/*.csv

Standard library only. Rows without a covariance are skipped; the truth is interpolated
linearly in time (its yaw taken from the earlier sample: groundtruth.csv needs a yaw column).
"""
import bisect
import csv
import math
import os
import sys


def read_truth(dataset):
    path = os.path.join(dataset, "groundtruth.csv")
    rows = list(csv.DictReader(open(path, newline="")))
    if not rows or "yaw" not in rows[0]:
        sys.exit(f"{path}: needs columns t,x,y,yaw")
    return [float(r["t"]) for r in rows], rows


def truth_at(times, rows, t):
    i = bisect.bisect_left(times, t)
    if i <= 0 or i >= len(rows):
        return None
    a, b = rows[i - 1], rows[i]
    w = (t - times[i - 1]) / (times[i] - times[i - 1])
    x = float(a["x"]) * (1 - w) + float(b["x"]) * w
    y = float(a["y"]) * (1 - w) + float(b["y"]) * w
    return x, y, float(a["yaw"])


def axes(times, truth, path):
    n = 0
    sums = dict(bias=0.0, e2=0.0, var=0.0, nees=0.0, ce2=0.0, cvar=0.0, cnees=0.0)
    for r in csv.DictReader(open(path, newline="")):
        if not r.get("cov_xx"):
            continue
        tr = truth_at(times, truth, float(r["t"]))
        if tr is None:
            continue
        x, y, yaw = tr
        ex, ey = float(r["x"]) - x, float(r["y"]) - y
        c, s = math.cos(yaw), math.sin(yaw)
        along, cross = c * ex + s * ey, -s * ex + c * ey
        pxx, pxy, pyy = float(r["cov_xx"]), float(r["cov_xy"]), float(r["cov_yy"])
        p_along = c * c * pxx + 2 * c * s * pxy + s * s * pyy
        p_cross = s * s * pxx - 2 * c * s * pxy + c * c * pyy
        if p_along <= 0 or p_cross <= 0:
            continue
        n += 1
        sums["bias"] += along
        sums["e2"] += along * along
        sums["var"] += p_along
        sums["nees"] += along * along / p_along
        sums["ce2"] += cross * cross
        sums["cvar"] += p_cross
        sums["cnees"] += cross * cross / p_cross
    return n, sums


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    times, truth = read_truth(sys.argv[1])
    print("method,estimates,along_bias_m,along_rms_m,along_sigma_m,along_nees,"
          "cross_rms_m,cross_sigma_m,cross_nees")
    for path in sys.argv[2:]:
        name = os.path.splitext(os.path.basename(path))[0]
        n, s = axes(times, truth, path)
        if n == 0:
            print(f"{name},0,,,,,,,")
            continue
        print(f"{name},{n},{s['bias'] / n:.3f},{math.sqrt(s['e2'] / n):.3f},"
              f"{math.sqrt(s['var'] / n):.3f},{s['nees'] / n:.2f},{math.sqrt(s['ce2'] / n):.3f},"
              f"{math.sqrt(s['cvar'] / n):.3f},{s['cnees'] / n:.2f}")


if __name__ == "__main__":
    main()
