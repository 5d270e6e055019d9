#pragma once
// The project's one random generator: Random123's counter-based Philox4x64-10. A block of
// four 64-bit words is a pure function of (key, counter), so sample i of stream s under a
// seed is the same whatever order, thread or shard computes it, on every platform. Every
// module that draws (the tolerance samplers, the Latin hypercube shuffles, the synthetic
// machines and measurements of calibration) keys it here with its own stream constant.

#include <array>
#include <cstdint>

#include <Random123/boxmuller.hpp>
#include <Random123/conventional/Engine.hpp>
#include <Random123/philox.h>
#include <Random123/uniform.hpp>

namespace zbar {

class Philox {
 public:
  Philox(std::uint64_t seed, std::uint64_t stream) : key_{{seed, stream}} {}

  // The four words of block (c0, c1).
  std::array<std::uint64_t, 4> block(std::uint64_t c0, std::uint64_t c1) const {
    const r123::Philox4x64::ctr_type c{{c0, c1, 0, 0}};
    const r123::Philox4x64::ctr_type out = r123::Philox4x64()(c, key_);
    return {out.v[0], out.v[1], out.v[2], out.v[3]};
  }

  // A word as a number in the open interval (0, 1) (fixed-point, centred in its cell).
  static double open_unit(std::uint64_t w) { return r123::u01fixedpt<double>(w); }
  // A word as a number in (0, 1].
  static double half_open_unit(std::uint64_t w) { return r123::u01<double>(w); }
  // Two words as two independent standard normals (Box-Muller).
  static std::array<double, 2> normals(std::uint64_t w0, std::uint64_t w1) {
    const r123::double2 n = r123::boxmuller(w0, w1);
    return {n.x, n.y};
  }

 private:
  r123::Philox4x64::key_type key_;
};

// A standard-library random engine over Philox (for std::shuffle and the like), keyed by
// (seed, stream); its output sequence is Random123's conventional Engine's.
using PhiloxEngine = r123::Engine<r123::Philox4x64>;
inline PhiloxEngine philox_engine(std::uint64_t seed, std::uint64_t stream) {
  return PhiloxEngine(r123::Philox4x64::ukey_type{{seed, stream}});
}

// Sequential draws from one Philox stream: draw n uses block (n, stream). For code that
// draws in a fixed order (synthetic machines and measurements); the samplers of the
// tolerance study address their blocks directly instead.
class PhiloxStream {
 public:
  PhiloxStream(std::uint64_t seed, std::uint64_t key_stream, std::uint64_t stream)
      : philox_(seed, key_stream), stream_(stream) {}
  // Two independent standard normals.
  std::array<double, 2> normals() {
    const auto w = next();
    return Philox::normals(w[0], w[1]);
  }
  // Uniform on (0, 1].
  double uniform() { return Philox::half_open_unit(next()[0]); }

 private:
  std::array<std::uint64_t, 4> next() { return philox_.block(counter_++, stream_); }
  Philox philox_;
  std::uint64_t stream_;
  std::uint64_t counter_ = 0;
};

}  // namespace zbar
