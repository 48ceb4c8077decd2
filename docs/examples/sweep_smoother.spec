# nav sweep spec (docs/sweep.md): the joint smoother (optimised pipeline) on the embedded
# simulated drive: its noise densities and the GPS loss scale, Latin hypercube samples, with
# 60 s GPS outages so the outage error measures how well the smoother bridges them.
pipeline = optimised
design = lhs
samples = 24
seed = 7
metrics = joint.*, outage.*, truth.*

[drive.embedded]
calibration = ../../datasets/default/circles.bag
log = ../../datasets/default/drive.bag
truth = ../../datasets/default/drive.truth.csv
truth-gps = ../../datasets/default/drive.truth_gps.csv

[base]
gps-outage = 60

[vary]
motion-noise = log:0.01:0.5:5
gyro-noise = log:1e-4:1e-2:5
accel-noise = log:0.005:0.2:5
mag-heading-noise = log:0.001:0.05:5
gps-loss-scale = log:0.5:8:5
