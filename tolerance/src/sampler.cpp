#include "zbar/tolerance/sampler.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

#include "batch.hpp"
#include "zbar/kinematics/counter_random.hpp"

namespace zbar::tolerance {

namespace {
// Distinct streams under one seed: the samples themselves and each replicate's shift.
constexpr std::uint64_t kSampleStream = 0x7a6261722d6d63ULL;  // "zbar-mc"
constexpr std::uint64_t kShiftStream = 0x7a6261722d716dULL;   // "zbar-qm"
constexpr std::uint64_t kLatinStream = 0x7a6261722d6c68ULL;   // "zbar-lh"
}  // namespace

void PhiloxSampler::fill(std::uint64_t sample, int dims, double* unit) const {
  const Philox rng(seed_, kSampleStream);
  for (int block = 0; 4 * block < dims; ++block) {
    const std::array<std::uint64_t, 4> out = rng.block(sample, static_cast<std::uint64_t>(block));
    for (int k = 0; k < 4 && 4 * block + k < dims; ++k) unit[4 * block + k] = Philox::open_unit(out[k]);
  }
}

void PhiloxSampler::fill16(std::uint64_t first, int dims, double* unit, int stride) const {
  static_assert(detail::kBatchLanes == 16);
  const int blocks = (dims + 3) / 4;
  if (blocks > 8) {
    for (int l = 0; l < 16; ++l) fill(first + static_cast<std::uint64_t>(l), dims, unit + l * stride);
    return;
  }
  alignas(64) double lanes[32][detail::kBatchLanes];
  detail::philox_units_simd(seed_, kSampleStream, first, blocks, lanes);
  for (int l = 0; l < 16; ++l)
    for (int k = 0; k < dims; ++k) unit[l * stride + k] = lanes[k][l];
}

void PhiloxSampler::fill16_by_coordinate(std::uint64_t first, int dims, double* unit) const {
  static_assert(detail::kBatchLanes == 16 && detail::kRegressionStride == 32);
  const int blocks = (dims + 3) / 4;
  if (blocks > 8) throw std::invalid_argument("fill16_by_coordinate: more than 32 numbers per sample");
  detail::philox_units_simd(seed_, kSampleStream, first, blocks, reinterpret_cast<double (*)[detail::kBatchLanes]>(unit));
}

SobolSampler::SobolSampler(int dims, std::uint64_t seed, int replicate)
    : dims_(dims), engine_(static_cast<std::size_t>(dims)), shift_{} {
  if (dims < 1 || dims > 64) throw std::invalid_argument("Sobol dimension " + std::to_string(dims) + " not in [1, 64]");
  const Philox rng(seed, kShiftStream);
  for (int block = 0; 4 * block < dims; ++block) {
    const std::array<std::uint64_t, 4> out =
        rng.block(static_cast<std::uint64_t>(replicate), static_cast<std::uint64_t>(block));
    for (int k = 0; k < 4 && 4 * block + k < dims; ++k) shift_[4 * block + k] = out[k];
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

namespace zbar::tolerance {

LatinHypercube::LatinHypercube(int dims, std::int64_t points, std::uint64_t seed, int replicate)
    : dims_(dims), points_(points) {
  if (points < 1 || points > std::int64_t(UINT32_MAX))
    throw std::invalid_argument("Latin hypercube point count " + std::to_string(points) + " not in [1, 2^32)");
  strata_.resize(static_cast<std::size_t>(dims) * static_cast<std::size_t>(points));
  for (int k = 0; k < dims; ++k) {
    const auto first = strata_.begin() + static_cast<std::ptrdiff_t>(k) * points;
    const auto last = first + points;
    std::iota(first, last, 0u);
    // Each (replicate, dimension) shuffles with its own Philox key, so designs are
    // independent and do not depend on the order they are built in.
    PhiloxEngine engine = philox_engine(
        seed, kLatinStream ^ (static_cast<std::uint64_t>(replicate) << 16) ^ static_cast<std::uint64_t>(k));
    std::shuffle(first, last, engine);
  }
}

void LatinHypercube::fill(std::int64_t point, const double* jitter, double* unit) const {
  const double inv = 1.0 / double(points_);
  for (int k = 0; k < dims_; ++k) {
    const std::uint32_t stratum = strata_[static_cast<std::size_t>(k) * static_cast<std::size_t>(points_) +
                                          static_cast<std::size_t>(point)];
    // Rounding can carry the top stratum's point to exactly 1, which no inverse CDF takes.
    unit[k] = std::min((double(stratum) + jitter[k]) * inv, 0x1.fffffffffffffp-1);
  }
}

}  // namespace zbar::tolerance
