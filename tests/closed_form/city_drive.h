// The 12-minute stop-and-go city drive several closed-form tests share: noise and biases, so
// there are stops, negative speed to clamp and NaN-free series; built once per test executable.
#pragma once

#include "common/synthetic_drive.h"

namespace nav::closed_form {

struct CityDrives {
  testing::SyntheticDrive circles, drive;
};

inline const CityDrives& City12Minutes() {
  static const CityDrives drives = [] {
    testing::SyntheticOptions o;
    o.accel_noise_mps2 = 0.05;
    o.gyro_noise_radps = 0.002;
    o.accel_x_bias_mps2 = 0.15;
    o.gps_noise_m = 0.3;
    CityDrives d;
    d.circles = testing::MakeCircles(o);
    d.drive = testing::MakeSyntheticDrive(testing::CityDrive(12.0), o);
    return d;
  }();
  return drives;
}

}  // namespace nav::closed_form
