#pragma once
// Counter-based random draws (Random123 Philox): draw i of stream s under a seed is a pure
// function of (seed, s, i), so results do not depend on the order of evaluation.
#include <cstdint>

#include <Random123/boxmuller.hpp>
#include <Random123/philox.h>
#include <Random123/uniform.hpp>

namespace zbar::calibration::detail {

class CounterRandom {
 public:
  CounterRandom(std::uint64_t seed, std::uint64_t stream) : key_{{seed, 0x7a626172ULL}}, stream_(stream) {}
  // Two independent standard normals.
  r123::double2 normals() {
    const auto r = next();
    return r123::boxmuller(r.v[0], r.v[1]);
  }
  // Uniform on (0, 1].
  double uniform() {
    const auto r = next();
    return r123::u01<double>(r.v[0]);
  }

 private:
  r123::Philox4x64::ctr_type next() {
    r123::Philox4x64::ctr_type c{{counter_++, stream_, 0, 0}};
    return r123::Philox4x64()(c, key_);
  }
  r123::Philox4x64::key_type key_;
  std::uint64_t stream_;
  std::uint64_t counter_ = 0;
};

}  // namespace zbar::calibration::detail
