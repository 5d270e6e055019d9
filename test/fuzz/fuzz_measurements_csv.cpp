// Measurement CSV (zbar calibrate's input). A file is refused with MeasurementFileError, or
// read into a set that to_csv writes and parse_measurements reads back unchanged; the
// assembly check against the reference machine refuses or passes, never more.
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "zbar/calibration/measurements.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_measurements_csv: %s\n", what);
    __builtin_trap();
  }
}

bool same(const zbar::calibration::MeasurementSet& a, const zbar::calibration::MeasurementSet& b) {
  if (a.poses.size() != b.poses.size() || a.observations.size() != b.observations.size()) return false;
  for (std::size_t i = 0; i < a.poses.size(); ++i)
    if (a.poses[i].id != b.poses[i].id || a.poses[i].boom_cyl_mm != b.poses[i].boom_cyl_mm ||
        a.poses[i].bucket_cyl_mm != b.poses[i].bucket_cyl_mm)
      return false;
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    const auto &x = a.observations[i], &y = b.observations[i];
    if (x.pose != y.pose || x.kind != y.kind || x.target() != y.target() || x.sigma != y.sigma) return false;
    if (x.kind == zbar::calibration::ObservationKind::Point ? x.point_mm != y.point_mm : x.angle_deg != y.angle_deg)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace zbar::calibration;
  static const zbar::Model model = zbar::default_model();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const MeasurementSet m = parse_measurements(text, "fuzz.csv");
    const MeasurementSet back = parse_measurements(to_csv(m), "fuzz-roundtrip.csv");
    require(same(m, back), "to_csv does not read back to the same measurements");
    require(m.value_count() == back.value_count(), "value counts differ after the round trip");
    require_poses_assemble(m, model);
  } catch (const MeasurementFileError&) {
  }
  return 0;
}
