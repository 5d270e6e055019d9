#pragma once
// How a tolerance zone turns uniform numbers into bore deviations.
//
// Each random input is one planar deviation (2 coordinates): one per bore in the bore
// model (14 inputs: every drawing tolerances its own bores), one per joint in the joint
// model (9 inputs: both bores of a joint move together, as in the reference study).
// Input k owns the unit coordinates 2k and 2k+1.
//
// Units: mm. Frame: each bore's body reference-pose frame (the machine file's frame).

#include <array>
#include <string>

#include <Eigen/Core>

#include "zbar/kinematics/machine.hpp"
#include "zbar/kinematics/tolerance_zone.hpp"

namespace zbar::tolerance {

inline constexpr int kMaxInputCount = kBoreCount;
inline constexpr int kMaxDimensionCount = 2 * kMaxInputCount;

// The zone maths (sigma, unit numbers to a deviation) and the bore/joint input layout live
// beside ToleranceSpec in kinematics (tolerance_zone.hpp), shared with calibration.
using ::zbar::normal_sigma_mm;
using ::zbar::ZoneMap;

class Perturbation {
 public:
  // Throws std::invalid_argument naming the value when the spec is unusable (containment
  // outside (0,1), non-positive radius).
  static Perturbation create(const ToleranceSpec& spec, bool truncated);

  ToleranceModel model() const { return layout_.model; }
  const BoreParameterLayout& layout() const { return layout_; }
  int input_count() const { return layout_.input_count; }
  int dimension_count() const { return layout_.parameter_count(); }
  // "boom:F" in the bore model (zbar::bore_name), the joint label in the joint model.
  std::string input_name(int input) const;
  const ZoneMap& zone(int input) const { return zones_[input]; }
  // Which input moves bore b.
  int input_of_bore(int bore) const { return layout_.input_of_bore[bore]; }

  // bores_out[b] = nominal[b] + deviation of b's input, from dimension_count() unit numbers.
  void apply(const double* unit, const std::array<Vec2, kBoreCount>& nominal,
             std::array<Vec2, kBoreCount>& bores_out) const;
  // The deviations themselves, one per input (mm).
  void deviations(const double* unit, Vec2* per_input) const;

 private:
  BoreParameterLayout layout_ = BoreParameterLayout::of(ToleranceModel::Bore);
  std::array<ZoneMap, kMaxInputCount> zones_{};
};

}  // namespace zbar::tolerance
