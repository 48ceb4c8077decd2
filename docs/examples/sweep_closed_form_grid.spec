# nav sweep spec (docs/sweep.md): a two-parameter grid over the embedded simulated drive, the
# vibration threshold against the stationary-window length (the forward-speed integration's two
# hand-set constants), for a heat map. Paths are relative to this file.
pipeline = closed-form
design = grid
metrics = speed.rmse.*, truth.*, dead_reckoning.final_error.*

[drive.embedded]
calibration = ../../datasets/default/circles.bag
log = ../../datasets/default/drive.bag
truth = ../../datasets/default/drive.truth.csv
truth-gps = ../../datasets/default/drive.truth_gps.csv

[base]
cf-mode = first-order
cf-cutoff = 0.02

[vary]
vibration-threshold = lin:0:0.6:7
stationary-window = list:0.25,0.5,1,2,4
