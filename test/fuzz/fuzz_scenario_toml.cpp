// Scenario files (TOML, zbar simulate-run's input). A file is refused with
// ScenarioFileError, or read into a scenario the virtual loader can run: at least one
// segment, every duration positive, finite and whole milliseconds, levers in [-1, 1],
// targets and start positions in [0, 100] %, and a finite total duration. The same text
// reads to the same scenario twice (no state kept between reads).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "zbar/simulation/scenario.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_scenario_toml: %s\n", what);
    __builtin_trap();
  }
}

bool in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

void check_command(const zbar::simulation::CylinderCommand& c) {
  require(in(c.lever, -1.0, 1.0), "a lever outside [-1, 1]");
  if (c.target_pct) require(in(*c.target_pct, 0.0, 100.0), "a target outside [0, 100] %");
}

bool same(const zbar::simulation::Scenario& a, const zbar::simulation::Scenario& b) {
  if (a.name != b.name || a.start_boom_pct != b.start_boom_pct || a.start_bucket_pct != b.start_bucket_pct ||
      a.road != b.road || a.segments.size() != b.segments.size())
    return false;
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    const auto &x = a.segments[i], &y = b.segments[i];
    if (x.name != y.name || x.duration_s != y.duration_s || x.speed_mps != y.speed_mps ||
        x.engine_rpm != y.engine_rpm || x.boom.lever != y.boom.lever || x.boom.target_pct != y.boom.target_pct ||
        x.bucket.lever != y.bucket.lever || x.bucket.target_pct != y.bucket.target_pct)
      return false;
  }
  const auto &p = a.plant, &q = b.plant;
  return p.vehicle.chassis_mass_kg == q.vehicle.chassis_mass_kg &&
         p.vehicle.tyre_vertical_stiffness_N_per_m == q.vehicle.tyre_vertical_stiffness_N_per_m &&
         p.hydraulics.oil_bulk_modulus_Pa == q.hydraulics.oil_bulk_modulus_Pa &&
         p.friction.viscosity_40C_mm2_per_s == q.friction.viscosity_40C_mm2_per_s &&
         p.friction.pin_radius_m == q.friction.pin_radius_m && p.sensors.lowpass_hz == q.sensors.lowpass_hz &&
         p.solver.relative_tolerance == q.solver.relative_tolerance &&
         p.payload_inertia_m2_per_kg == q.payload_inertia_m2_per_kg;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace zbar::simulation;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const Scenario s = parse_scenario(text, "fuzz.toml");
    require(!s.segments.empty(), "a scenario without segments");
    require(in(s.start_boom_pct, 0.0, 100.0) && in(s.start_bucket_pct, 0.0, 100.0), "a start outside [0, 100] %");
    for (const Segment& seg : s.segments) {
      require(std::isfinite(seg.duration_s) && seg.duration_s > 0.0, "a segment duration not positive and finite");
      require(std::isfinite(seg.speed_mps) && std::isfinite(seg.engine_rpm) && seg.engine_rpm >= 0.0,
              "a speed or engine speed not finite");
      check_command(seg.boom);
      check_command(seg.bucket);
    }
    require(std::isfinite(s.duration_s()) && s.duration_s() > 0.0, "the total duration is not finite");
    const auto& f = s.plant.friction;
    require(f.viscosity_100C_mm2_per_s < f.viscosity_40C_mm2_per_s, "the 100 C viscosity is not below the 40 C one");
    for (const auto& r : f.pin_radius_m)
      if (r) require(std::isfinite(*r) && *r > 0.0, "a pin radius not positive");
    require(same(s, parse_scenario(text, "fuzz.toml")), "the same text read twice differs");
  } catch (const ScenarioFileError&) {
  }
  return 0;
}
