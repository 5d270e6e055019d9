#pragma once
// Unit numbers in (0, 1) for the tolerance samples.
//
// Plain Monte Carlo uses Random123's counter-based Philox4x64: sample i's numbers are a
// pure function of (seed, i), so a run split over any threads, order or shards gives the
// same samples. QMC uses Sobol points (Boost.Random) with a random digital shift per
// replicate (drawn from Philox), so that independent replicates give standard errors.

#include <cstdint>

#include <boost/random/sobol.hpp>

namespace zbar::tolerance {

class PhiloxSampler {
 public:
  explicit PhiloxSampler(std::uint64_t seed) : seed_(seed) {}
  // dims unit numbers of sample `sample`, open at both ends.
  void fill(std::uint64_t sample, int dims, double* unit) const;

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

}  // namespace zbar::tolerance
