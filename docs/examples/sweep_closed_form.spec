# nav sweep spec (docs/sweep.md): the closed-form pipeline on the embedded simulated drive,
# one parameter at a time around the base: complementary-filter cutoff, vibration threshold,
# stationary-window length. Paths are relative to this file.
pipeline = closed-form
design = oat
metrics = heading.rms.*, speed.*, dead_reckoning.final_error.*, truth.*, error.*

[drive.embedded]
calibration = ../../datasets/default/circles.bag
log = ../../datasets/default/drive.bag
truth = ../../datasets/default/drive.truth.csv
truth-gps = ../../datasets/default/drive.truth_gps.csv

[base]
cf-mode = first-order
cf-cutoff = 0.02
vibration-threshold = 0.3
stationary-window = 1

[vary]
cf-cutoff = log:0.002:0.5:9
vibration-threshold = lin:0:0.6:7
stationary-window = list:0.25,0.5,1,2,4
