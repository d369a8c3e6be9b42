#!/usr/bin/env python3
"""Notebook-style tour of the tagnav Python module (docs/python.md): simulate a drive, run
three methods on it, score them, and plot the trajectories and the error CDF.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/compare_methods.py \
        -o compare_methods.png

Each "# %%" block is a notebook cell (VS Code / Jupytext run them one by one).
"""

# %% Setup
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import tagnav  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("-o", "--output", default="compare_methods.png", help="PNG to write")
parser.add_argument("--seed", type=int, default=1, help="simulation seed")
args = parser.parse_args()

# %% Simulate: S Table 4 pattern 6, a lane change in the comprehensive tunnel (walls tagged
# every 6 m, one roof antenna, S's in-vehicle sensors). A dict with the same keys works too.
drive = tagnav.simulate(ROOT / "scenarios" / "song_pattern6_lane_change_straight.yaml",
                        seed=args.seed)
print(drive)

# %% Locate with three of S's methods. The dataset's RSSI is S's normalised 0-255 scale, so
# the methods get a log-distance model on that scale (-50 dBm at 1 m -> 170, 20 dB/decade ->
# 85 units); `tagnav.calibrate` fits one from survey samples instead.
config = {"ranging": {"r1": 170, "exponent": 8.5}}
methods = ["multilateration", "fusion-ekf", "fukf"]
runs = {m: tagnav.locate(drive, m, config=config) for m in methods}

# %% Score against the ground truth.
metrics = {m: tagnav.evaluate(drive, run) for m, run in runs.items()}
print(f"{'method':<16}{'estimates':>10}{'rms [m]':>10}{'p95 [m]':>10}{'lane %':>8}")
for m in methods:
    h = metrics[m]["horizontal_m"]
    lane = metrics[m]["lane_rate"]
    print(f"{m:<16}{len(runs[m].estimates):>10}{h['rms']:>10.2f}{h['p95']:>10.2f}"
          f"{100 * lane if lane is not None else float('nan'):>8.1f}")

# %% Plot: trajectories over the road, and the CDF of the horizontal error.
figure, (map_axes, cdf_axes) = plt.subplots(1, 2, figsize=(13, 5),
                                            gridspec_kw={"width_ratios": [1.6, 1]})
truth = drive.groundtruth
road = drive.meta["road"]
centre = road["centreline"][:, :2]
# Road edges: the centreline offset by half the road width along its left normal.
tangent = np.gradient(centre, axis=0)
normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) / np.linalg.norm(tangent, axis=1)[:, None]
half_width = 0.5 * sum(road["lane_widths_m"])
for side in (-1, 1):
    edge = centre + side * half_width * normal
    map_axes.plot(edge[:, 0], edge[:, 1], color="0.5", lw=1,
                  label="road edges" if side == 1 else None)
map_axes.plot(truth["x"], truth["y"], color="black", lw=2, label="ground truth")
for m in methods:
    e = runs[m].estimates
    map_axes.plot(e["x"], e["y"], marker=".", ms=3, lw=0.8, label=m)
tags = drive.tags
map_axes.scatter(tags["x"], tags["y"], s=6, marker="s", color="tab:olive", label="tags")
map_axes.set_xlabel("east x [m]")
map_axes.set_ylabel("north y [m]")
map_axes.set_aspect("equal", adjustable="datalim")
map_axes.set_title("Trajectories (ENU)")
map_axes.legend(loc="best", fontsize=8)

for m in methods:
    cdf = metrics[m]["cdf"]
    cdf_axes.step(cdf["error_m"], cdf["fraction"], where="post",
                  label=f"{m} (RMS {metrics[m]['horizontal_m']['rms']:.2f} m)")
cdf_axes.set_xlabel("horizontal error [m]")
cdf_axes.set_ylabel("fraction of epochs")
cdf_axes.set_ylim(0, 1.02)
cdf_axes.set_xlim(left=0)
cdf_axes.grid(alpha=0.3)
cdf_axes.set_title("Error CDF")
cdf_axes.legend(loc="lower right", fontsize=8)
figure.suptitle(f"tagnav {tagnav.__version__}: S Table 4 pattern 6, seed {args.seed}")
figure.tight_layout()

output = pathlib.Path(args.output)
output.parent.mkdir(parents=True, exist_ok=True)
figure.savefig(output, dpi=110)
print(f"wrote {output}")

# %% The numbers behind the plot are plain arrays, e.g. the per-epoch lateral error:
lateral = metrics["fukf"]["per_epoch"]["lateral_m"]
print(f"fukf |lateral| median {np.nanmedian(np.abs(lateral)):.2f} m")
