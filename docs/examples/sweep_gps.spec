# nav sweep spec (docs/sweep.md): GPS studies with the closed-form pipeline on the embedded
# simulated drive: GPS rate decimation, added GPS noise and the outage length of the outage
# metric, one at a time around a 1 Hz, no-added-noise, 60 s-outage base.
pipeline = closed-form
design = oat
metrics = heading.rms.complementary, speed.rmse.*, gps_outage.*, dead_reckoning.final_error.*, truth.*

[drive.embedded]
calibration = ../../datasets/default/circles.bag
log = ../../datasets/default/drive.bag
truth = ../../datasets/default/drive.truth.csv
truth-gps = ../../datasets/default/drive.truth_gps.csv

[base]
cf-mode = first-order
gps-decimate = 1
gps-noise = 0
gps-outage = 60

[vary]
gps-decimate = 1,2,5,10
gps-noise = 0,2,5,10
gps-outage = 30,60,120
