#pragma once
// Sensor logs in the virtual loader's layout (time_s, boom_rod_kPa, boom_head_kPa,
// boom_pos_pct, bucket_rod_kPa, bucket_head_kPa, bucket_pos_pct, optional accel_x_mps2,
// accel_y_mps2 and true_payload_kg; other columns ignored), read strictly: the first
// damaged row is an error naming FILE:LINE and the column.

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace zbar::firmware {

struct LogError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct LogRow {
  double time_s = 0.0;
  std::array<double, 8> channel{};  // fxcore::Channel order: kPa, %, m/s^2
  std::optional<double> true_payload_kg;
  int line = 0;
};

struct SensorLog {
  std::string source;
  bool has_accelerometer = false;
  std::vector<LogRow> rows;
};

SensorLog read_sensor_log(const std::string& path);
SensorLog parse_sensor_log(const std::string& text, const std::string& source);

}  // namespace zbar::firmware
