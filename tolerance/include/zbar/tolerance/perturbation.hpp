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
#include <cstddef>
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

// Phi^-1(p) for p in (0, 1): Wichura's AS 241 with a logarithm of its own, so that the
// study's SIMD lanes (every target) and this scalar function give the same bits; within a few
// ulp of the exact quantile (Boost.Math's erfc_inv in long double agrees to 1e-15 relative).
// The tolerance study's normal zones draw through it; ZoneMap::deviation (shared with the
// calibration's synthetic machines) keeps Boost's.
double standard_normal_quantile(double p);
// z[i] = standard_normal_quantile(p[i]) for i < n, bit for bit, in SIMD lanes (Google
// Highway, the best target the processor has).
void standard_normal_quantiles(const double* p, std::size_t n, double* z);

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
  // The deviations themselves, one per input (mm). An untruncated normal zone maps each unit
  // number through standard_normal_quantile (below) and scales it by sigma; the other zones
  // through ZoneMap::deviation.
  void deviations(const double* unit, Vec2* per_input) const;
  // The same with the standard normal quantiles of the unit numbers given
  // (standard_normal[i] = standard_normal_quantile(unit[i]), computed in SIMD lanes by the
  // study): the same bits.
  void deviations(const double* unit, const double* standard_normal, Vec2* per_input) const;

 private:
  BoreParameterLayout layout_ = BoreParameterLayout::of(ToleranceModel::Bore);
  std::array<ZoneMap, kMaxInputCount> zones_{};
};

}  // namespace zbar::tolerance
