// How hard is the virtual loader? For each scenario under examples/runs/ this runs the
// plant and reads its log the way a static scale would: zbar::payload_from_boom_pressures
// on the logged (sensor) boom pressures and stroke positions, g only, no acceleration,
// with the drawing's geometry. It prints the 95th percentile of |error| in % of full
// scale for parked rows (machine and linkage still) and moving rows, the raise-versus-
// lower hysteresis at matched boom positions, and the transport run's acceleration and
// pressure figures. Usage: zbar_sim_realism [PAYLOAD_KG] [SEED] [--ideal]
// (--ideal: static and Coulomb friction and sensor errors off, as zbar simulate-run --ideal)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/statics.hpp"
#include "zbar/simulation/simulate.hpp"

using namespace zbar;
using namespace zbar::simulation;

namespace {

int col(const std::string& n) {
  const auto& c = log_columns();
  return static_cast<int>(std::find(c.begin(), c.end(), n) - c.begin());
}

double p95(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::floor(0.95 * static_cast<double>(v.size() - 1)))];
}

// The static scale's reading of one row (sensor columns only).
bool static_payload(const Model& m, const LogRow& r, double& kg) {
  const CylinderSpec& b = m.boom_cylinder();
  const CylinderSpec& k = m.bucket_cylinder();
  const double lb = b.retracted_mm + b.stroke_mm * r[col("boom_pos_pct")] / 100.0 + m.machine().sensors.boom_stroke_offset_mm;
  const double lk = k.retracted_mm + k.stroke_mm * r[col("bucket_pos_pct")] / 100.0 + m.machine().sensors.bucket_stroke_offset_mm;
  PoseData<double> d;
  if (solve_pose(m.geometry(), lb, lk, d) != PoseStatus::Ok) return false;
  solve_rates(m.geometry(), lb, lk, d);
  return payload_from_boom_pressures(m, d, r[col("boom_head_kPa")] * 1e-3, r[col("boom_rod_kPa")] * 1e-3, kg) ==
         StaticsStatus::Ok;
}

}  // namespace

int main(int argc, char** argv) {
  const double payload = argc > 1 ? std::atof(argv[1]) : 3945.0;
  const unsigned long seed = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 1;
  const bool ideal = argc > 3 && std::string(argv[3]) == "--ideal";
  const Model model = default_model();
  const double fs = model.machine().full_scale_payload_kg;
  std::printf("payload %.0f kg, seed %lu, full scale %.0f kg%s\n\n", payload, seed, fs, ideal ? ", ideal" : "");
  std::printf("%-24s %10s %10s %10s %10s\n", "scenario", "parked_p95", "moving_p95", "parked_n", "moving_n");
  for (const char* name : {"static-raise-lower", "transport", "transport-raise-lower", "truck-loading"}) {
    const Scenario s = load_scenario(std::string(ZBAR_EXAMPLES_DIR) + "/runs/" + name + ".toml");
    SimulationOptions o;
    o.payload_kg = payload;
    o.seed = seed;
    o.ideal = ideal;
    std::vector<LogRow> rows;
    simulate(model, s, o, [&](const LogRow& r) { rows.push_back(r); });
    std::vector<double> parked, moving;
    // Raise vs lower at matched boom positions (5 % bins), true pressures: the friction's share.
    std::map<int, std::pair<double, int>> up, down;
    double ax2 = 0, axmax = -1e9, axmin = 1e9, hmin = 1e12, hmax = -1e12;
    int nmove = 0;
    for (const LogRow& r : rows) {
      if (r[col("time_s")] < 1.0) continue;  // the filters' start
      double kg;
      if (!static_payload(model, r, kg)) continue;
      const double err = 100.0 * std::abs(kg - payload) / fs;
      (r[col("true_still")] == 1.0 ? parked : moving).push_back(err);
      const double v = r[col("true_boom_vel_mmps")];
      const int bin = static_cast<int>(r[col("boom_pos_pct")] / 5.0);
      if (std::string(name) == "static-raise-lower") {  // parked throughout
        if (v > 20.0) up[bin].first += kg, up[bin].second++;
        if (v < -20.0) down[bin].first += kg, down[bin].second++;
      }
      if (std::abs(r[col("true_ground_speed_mps")]) > 3.0) {
        const double ax = r[col("accel_x_mps2")];
        ax2 += ax * ax;
        axmax = std::max(axmax, ax);
        axmin = std::min(axmin, ax);
        hmin = std::min(hmin, r[col("boom_head_kPa")]);
        hmax = std::max(hmax, r[col("boom_head_kPa")]);
        ++nmove;
      }
    }
    std::printf("%-24s %9.2f%% %9.2f%% %10zu %10zu\n", name, p95(parked), p95(moving), parked.size(), moving.size());
    double hyst = 0;
    int nb = 0;
    for (const auto& [bin, u] : up)
      if (auto it = down.find(bin); it != down.end() && u.second >= 5 && it->second.second >= 5) {
        hyst += u.first / u.second - it->second.first / it->second.second;
        ++nb;
      }
    if (nb) std::printf("    parked raise - lower, static reading at matched positions: %.0f kg (%d bins)\n", hyst / nb, nb);
    if (nmove)
      std::printf("    at over 3 m/s: accel_x RMS %.2f m/s^2, peaks %+.2f / %+.2f m/s^2; boom head %.1f .. %.1f MPa\n",
                  std::sqrt(ax2 / nmove), axmax, axmin, hmin * 1e-3, hmax * 1e-3);
  }
  return 0;
}
