// The quirks of real student recordings (docs/loading.md, "Real-log quirks"), reproduced on a
// simulated drive so that tests and users can check the whole loading chain against a truth:
//   nav simulate --route r.txt --quirk stamp-midnight --quirk mag-tesla --out DIR
// Each quirk changes one of three stages, all through the existing simulator and writers:
//   the recording   (SimulationConfig: IMU/GPS rate, mounting),
//   the timeline    (the simulated Drive and its truth: a second recording an hour later),
//   the stored form (DriveToTables' tables and how the writers lay them out: stamps, record
//                    times, sentences, units, topics, files, CSV style).
#pragma once

#include <string>
#include <vector>

#include "nav/io/message_table.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace nav::sim {

struct QuirkInfo {
  const char* name;
  const char* what;  // what the real logs did, one line
  bool csv_only;     // only the csv format can hold it
};

// Every quirk, in the order docs/loading.md lists them.
const std::vector<QuirkInfo>& Quirks();

// Throws nav::Error for an unknown name (listing the known ones) or a csv-only quirk asked of
// another format.
void CheckQuirks(const std::vector<std::string>& quirks, const std::string& format);

bool HasQuirk(const std::vector<std::string>& quirks, const std::string& name);

// Simulate(config, route) with the recording and timeline quirks applied: imu-1hz (1 Hz IMU),
// gps-sparse (0.78 Hz GPS with a quarter of the fixes dropped: 2.6-3.8 s gaps), mount-backward
// (sensor x to the rear), hour-gap (everything from the middle of the stop nearest the middle of
// the drive on, truth included, an hour later: two recordings in one file, each starting and
// ending parked).
SimulatedDrive SimulateWithQuirks(SimulationConfig config, const Route& route,
                                  const std::vector<std::string>& quirks);

// The stored-form quirks on DriveToTables' tables (lab4 or standard layout, ROS1 or ROS2 names):
// stamp-midnight, stamp-zero, stamp-nsecs-seconds, record-bunched, utc-day-off, bytes-repr,
// no-checksum, gyro-rad-twice, topic-no-slash, csv-headerless-spill (sentences without CR/LF,
// garbage covariance columns), csv-covariance-tuples (bagpy's quoted "(0.0, ...)" IMU
// covariances). mag-tesla, split-files and the CSV layouts are the writers'
// (nav/sim/drive_files.h).
void ApplyTableQuirks(const std::vector<std::string>& quirks, std::vector<MessageTable>& tables);

}  // namespace nav::sim
