// Synthetic ROS2 tables for the rosbag2 and MCAP tests: sensor_msgs/msg/Imu at 40 Hz and
// sensor_msgs/msg/NavSatFix at 1 Hz, every column filled with a value that depends on the row.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/message_table.h"

namespace nav::testing {

inline MessageTable Ros2Table(const std::string& topic, const std::string& type, std::size_t rows,
                              TimeNs t0_ns, TimeNs period_ns) {
  MessageRegistry registry(RosDialect::kRos2);
  AddRos2StandardTypes(registry);
  const CdrCodec codec(registry, type);
  MessageTable table;
  table.topic = topic;
  table.message_type = type;
  table.message_definition = Ros2FullDefinition(registry, type);
  codec.PrepareTable(table);
  for (std::size_t row = 0; row < rows; ++row) {
    const TimeNs t = t0_ns + static_cast<TimeNs>(row) * period_ns;
    table.record_time_ns.push_back(t + 1000);
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kText) {
        column.texts.push_back(topic.substr(1) + "_frame");
      } else if (column.name == "header.stamp.sec") {
        column.numbers.push_back(static_cast<double>(t / kNanosPerSecond));
      } else if (column.name == "header.stamp.nanosec") {
        column.numbers.push_back(static_cast<double>(t % kNanosPerSecond));
      } else if (column.name == "status.status" || column.name == "position_covariance_type") {
        column.numbers.push_back(static_cast<double>(row % 3));
      } else if (column.name == "status.service") {
        column.numbers.push_back(1);
      } else {
        column.numbers.push_back(
            std::sin(0.01 * static_cast<double>(row) + static_cast<double>(column.name.size())));
      }
    }
  }
  return table;
}

inline std::vector<MessageTable> ImuAndGpsTables(std::size_t seconds) {
  const TimeNs t0 = 1'774'632'156'000'000'000;
  return {Ros2Table("/imu", "sensor_msgs/msg/Imu", seconds * 40, t0, 25'000'000),
          Ros2Table("/gps", "sensor_msgs/msg/NavSatFix", seconds, t0 + 3'000'000, 1'000'000'000)};
}

// Every column and record time of `actual` equals `expected` (same topic).
inline void ExpectSameTable(const MessageTable& expected, const MessageTable& actual) {
  EXPECT_EQ(actual.topic, expected.topic);
  EXPECT_EQ(actual.record_time_ns, expected.record_time_ns) << expected.topic;
  ASSERT_EQ(actual.columns.size(), expected.columns.size()) << expected.topic;
  for (std::size_t c = 0; c < expected.columns.size(); ++c) {
    const Column& e = expected.columns[c];
    const Column* a = actual.Find(e.name);
    ASSERT_NE(a, nullptr) << e.name;
    EXPECT_EQ(a->numbers, e.numbers) << e.name;
    EXPECT_EQ(a->texts, e.texts) << e.name;
  }
}

inline const MessageTable* FindTable(const LogContents& contents, const std::string& topic) {
  for (const MessageTable& table : contents.tables) {
    if (table.topic == topic) return &table;
  }
  return nullptr;
}

}  // namespace nav::testing
