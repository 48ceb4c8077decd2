"""A small sensitivity study as a Python loop (docs/python.md): the joint smoother's motion-model
noise density swept over a factor of 256 on a short simulated drive, and what it does to its lever
arm x_c, its 95 % interval and the position error against the simulator's truth (nav compare's
truth rows). Writes a matplotlib
figure (Agg backend, no display needed).

    PYTHONPATH=build/python /usr/bin/python3 docs/examples/sensitivity.py [--out FIGURE.png]
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import nav  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="sensitivity.png", help="figure file")
parser.add_argument("--duration", type=float, default=240.0, help="simulated drive length [s]")
args = parser.parse_args()

here = os.path.dirname(os.path.abspath(__file__))
route = os.path.join(here, "..", "..", "datasets", "default", "drive_route.txt")
circles = nav.simulate(donuts=True, seed=4)
drive = nav.simulate(route=route, duration=args.duration, seed=5)
true_x_c = drive.truth.constants["x_c_m"]

densities = [0.003125, 0.0125, 0.05, 0.2, 0.8]  # [m/sqrt(s)]; 0.05 is the default
rows = []
for density in densities:
    # nav compare with the truth: its truth/* rows score the optimised estimates.
    result = nav.compare(calibration=circles, drive=drive, truth=drive, outage_metric=False,
                         motion_noise=density)
    joint_x_c = result.optimised.estimate("lever_arm_x_c", "joint")
    x_c, low, high = joint_x_c["value"], joint_x_c["ci95_low"], joint_x_c["ci95_high"]
    table = result.comparison.set_index(["group", "metric"])
    rms = table.loc[("truth", "position_rms"), "optimised"]
    rows.append((density, x_c, low, high, rms))
    print(f"motion noise {density:.4f} m/sqrt(s): x_c {x_c:.3f} m [{low:.3f}, {high:.3f}], "
          f"position RMS {rms:.2f} m")

d, x, lo, hi, rms = map(np.array, zip(*rows))
figure, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
top.errorbar(d, x, yerr=[x - lo, hi - x], fmt="o-", capsize=3, label="x_c, 95 % interval")
top.axhline(true_x_c, color="k", ls="--", label="truth")
top.set_ylabel("x_c [m]")
top.legend()
bottom.plot(d, rms, "s-")
bottom.set_ylabel("position RMS [m]")
bottom.set_xlabel("joint smoother motion-model density [m/sqrt(s)]")
bottom.set_xscale("log")
figure.tight_layout()
figure.savefig(args.out, dpi=80)
print(f"figure: {args.out}")
