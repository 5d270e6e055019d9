#pragma once
// A scenario: what the operator does (lever commands, target positions, ground speed,
// engine speed) segment by segment, over which ground, and any plant parameter that
// differs from its documented default (parameters.hpp). Files are TOML under
// examples/runs/; unknown keys and impossible values are errors naming FILE:LINE and
// the field, like machine files.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "zbar/simulation/parameters.hpp"

namespace zbar::simulation {

class ScenarioFileError : public std::runtime_error {
 public:
  ScenarioFileError(std::string source, int line, std::string field, const std::string& message);
  const std::string& source() const { return source_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }

 private:
  std::string source_;
  int line_;
  std::string field_;
};

// One cylinder's command in a segment. The lever is in [-1, 1] (+ extends). With a target
// the operator holds the lever at |lever| towards the target and closes it linearly over
// the last target_band of the stroke, so the cylinder stops there; without one the lever
// is held open (a cylinder so driven ends on its end-of-stroke cushion).
struct CylinderCommand {
  double lever = 0.0;
  std::optional<double> target_pct;  // percent of stroke as its sensor reads it
};

struct Segment {
  std::string name;
  double duration_s = 0.0;
  double speed_mps = 0.0;  // ground-speed target (negative = reverse), reached at the vehicle's limits
  double engine_rpm = 1800.0;
  CylinderCommand boom, bucket;
};

enum class RoadClass { Level, A, B, C, D, E, F, G, H };

struct Scenario {
  std::string name;
  std::string source;  // file name, for messages
  double start_boom_pct = 10.0;
  double start_bucket_pct = 50.0;
  RoadClass road = RoadClass::Level;
  std::vector<Segment> segments;
  PlantParameters plant;

  double duration_s() const;
};

Scenario parse_scenario(std::string_view toml_text, const std::string& source);
Scenario load_scenario(const std::filesystem::path& path);

const char* name(RoadClass c);

}  // namespace zbar::simulation
