#include "zbar/tolerance/sampler.hpp"

#include <stdexcept>
#include <string>

#include <Random123/philox.h>
#include <Random123/uniform.hpp>

namespace zbar::tolerance {

namespace {
// Distinct streams under one seed: the samples themselves and each replicate's shift.
constexpr std::uint64_t kSampleStream = 0x7a6261722d6d63ULL;  // "zbar-mc"
constexpr std::uint64_t kShiftStream = 0x7a6261722d716dULL;   // "zbar-qm"
}  // namespace

void PhiloxSampler::fill(std::uint64_t sample, int dims, double* unit) const {
  r123::Philox4x64 rng;
  const r123::Philox4x64::key_type key = {{seed_, kSampleStream}};
  for (int block = 0; 4 * block < dims; ++block) {
    const r123::Philox4x64::ctr_type ctr = {{sample, static_cast<std::uint64_t>(block), 0, 0}};
    const r123::Philox4x64::ctr_type out = rng(ctr, key);
    for (int k = 0; k < 4 && 4 * block + k < dims; ++k) unit[4 * block + k] = r123::u01fixedpt<double>(out.v[k]);
  }
}

SobolSampler::SobolSampler(int dims, std::uint64_t seed, int replicate)
    : dims_(dims), engine_(static_cast<std::size_t>(dims)), shift_{} {
  if (dims < 1 || dims > 64) throw std::invalid_argument("Sobol dimension " + std::to_string(dims) + " not in [1, 64]");
  r123::Philox4x64 rng;
  const r123::Philox4x64::key_type key = {{seed, kShiftStream}};
  for (int block = 0; 4 * block < dims; ++block) {
    const r123::Philox4x64::ctr_type ctr = {
        {static_cast<std::uint64_t>(replicate), static_cast<std::uint64_t>(block), 0, 0}};
    const r123::Philox4x64::ctr_type out = rng(ctr, key);
    for (int k = 0; k < 4 && 4 * block + k < dims; ++k) shift_[4 * block + k] = out.v[k];
  }
}

void SobolSampler::start(std::uint64_t point) { engine_.seed(point); }

void SobolSampler::next(double* unit) {
  for (int k = 0; k < dims_; ++k) {
    // The shifted point's top 53 bits, centred in their cell: never 0, never 1.
    const std::uint64_t x = engine_() ^ shift_[k];
    unit[k] = (static_cast<double>(x >> 11) + 0.5) * 0x1.0p-53;
  }
}

}  // namespace zbar::tolerance
