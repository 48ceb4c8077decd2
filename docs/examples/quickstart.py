"""nav from Python in a few lines (docs/python.md): load the embedded default data, run the Ceres
optimisation, print the lever arm x_c with its 95 % interval and the comparison with the
closed-form pipeline.

    PYTHONPATH=build/python /usr/bin/python3 docs/examples/quickstart.py
"""

import logging
import os

import nav

logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "datasets", "default")
circles = os.path.join(data, "circles.bag")
drive = nav.load(os.path.join(data, "drive.bag"))
print(f"drive: {len(drive.imu)} IMU samples, {len(drive.gps)} GPS fixes, "
      f"{len(drive.warnings)} loader warnings")

result = nav.compare(calibration=circles, drive=drive, outage_metric=False)
x_c, low, high = result.optimised.x_c
print(f"x_c = {x_c:.3f} m, 95 % interval [{low:.3f}, {high:.3f}] m "
      f"(closed form: {result.closed_form.x_c_m:.3f} m)")
print()
print(result.comparison.to_string(index=False))
