#pragma once
// Unit numbers in (0, 1) for the tolerance samples.
//
// Plain Monte Carlo uses Random123's counter-based Philox4x64: sample i's numbers are a
// pure function of (seed, i), so a run split over any threads, order or shards gives the
// same samples. QMC uses Sobol points (Boost.Random) with a random digital shift per
// replicate (drawn from Philox), so that independent replicates give standard errors.
// Latin hypercube designs stratify every coordinate: replicate r's n points use each of
// the n strata of each coordinate once, in an order shuffled by a Philox engine, and sit
// inside their stratum where the sample's own Philox numbers put them.

#include <cstdint>
#include <vector>

#include <boost/random/sobol.hpp>

namespace zbar::tolerance {

class PhiloxSampler {
 public:
  explicit PhiloxSampler(std::uint64_t seed) : seed_(seed) {}
  // dims unit numbers of sample `sample`, open at both ends.
  void fill(std::uint64_t sample, int dims, double* unit) const;
  // The same for the 16 samples first, first + 1, ..., first + 15 at once (Philox in SIMD
  // lanes, the same numbers): sample first + l's at unit + l * stride.
  void fill16(std::uint64_t first, int dims, double* unit, int stride) const;
  // The same numbers coordinate by coordinate: sample first + l's number k at unit[16 k + l]
  // (unit holds 16 x 32 numbers; rows from dims up to a multiple of 4 are filled too).
  void fill16_by_coordinate(std::uint64_t first, int dims, double* unit) const;

 private:
  std::uint64_t seed_;
};

// One replicate of a digitally shifted Sobol sequence. Not thread-safe: one per chunk.
class SobolSampler {
 public:
  SobolSampler(int dims, std::uint64_t seed, int replicate);
  // Positions the sequence so that the next call to next() returns point `point`.
  void start(std::uint64_t point);
  void next(double* unit);
  int dims() const { return dims_; }

 private:
  int dims_;
  boost::random::sobol_engine<std::uint64_t, 64> engine_;
  std::uint64_t shift_[64];
};

// One replicate's Latin hypercube: dims x points stratum indices (4 bytes each), so
// memory grows with the point count (the study caps it).
class LatinHypercube {
 public:
  LatinHypercube(int dims, std::int64_t points, std::uint64_t seed, int replicate);
  // The unit numbers of point `point` of this design; `jitter` (dims numbers in (0, 1))
  // places it inside its strata.
  void fill(std::int64_t point, const double* jitter, double* unit) const;
  std::int64_t points() const { return points_; }

 private:
  int dims_;
  std::int64_t points_;
  std::vector<std::uint32_t> strata_;  // dimension k's permutation at [k * points, (k + 1) * points)
};

}  // namespace zbar::tolerance
