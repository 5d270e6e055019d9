// Parameter sets of the fixed-point estimator core (zbar export-estimator's output, read by
// the firmware from flash and by zbar firmware-run --host), on the host build of the core.
//
// The first byte chooses: odd, the harness writes a valid CRC-32 over the rest before the
// core reads it (setting total_bytes to the input's size when it points outside), so that
// mutated sets reach the structural checks and the update instead of stopping at the
// checksum; even, the bytes go to the core as they are. Whatever the core accepts must
// update without undefined behaviour (UBSan traps on signed overflow, shifts, bounds) and
// report through its status: a set it refuses gives kStatusNoParams and no estimate; a set
// it takes gives no kStatusNoParams, the rail bits of exactly the codes at 0 or 4095, and
// the payload its trace holds (inside a weighing window, kStatusHeld, an earlier row's).
#include <array>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "zbar/estimator_core/estimator.hpp"

namespace {

using namespace zbar::fxcore;

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_parameter_set: %s\n", what);
    __builtin_trap();
  }
}

struct Bytes {
  const std::uint8_t* data = nullptr;
  std::uint32_t size = 0;
  std::uint8_t byte(std::uint32_t offset) const { return offset < size ? data[offset] : std::uint8_t(0); }
};

void put_u32(std::vector<std::uint8_t>& b, std::uint32_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::uint32_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Fixed input rows: mid-range, both rails, beyond the converter, and a pseudo-random walk.
std::vector<std::array<std::uint16_t, kChannelCount>> rows() {
  std::vector<std::array<std::uint16_t, kChannelCount>> r;
  r.push_back({2048, 2048, 2048, 2048, 2048, 2048, 2048, 3000});
  r.push_back({1200, 300, 900, 250, 1500, 2600, 2040, 2560});
  r.push_back({0, 0, 0, 0, 0, 0, 0, 0});
  r.push_back({4095, 4095, 4095, 4095, 4095, 4095, 4095, 4095});
  r.push_back({65535, 4096, 1, 4094, 65535, 1, 4094, 2});
  std::uint32_t x = 12345u;
  for (int k = 0; k < 11; ++k) {
    std::array<std::uint16_t, kChannelCount> row{};
    for (auto& c : row) {
      x = x * 1664525u + 1013904223u;
      c = static_cast<std::uint16_t>((x >> 16) % 4097u);
    }
    r.push_back(row);
  }
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto inputs = rows();
  if (size < 1 || size > (1u << 20)) return 0;
  std::vector<std::uint8_t> set(data + 1, data + size);
  const std::uint32_t n = static_cast<std::uint32_t>(set.size());
  if ((data[0] & 1u) && n >= 12) {
    std::uint32_t total = 0;
    for (int i = 0; i < 4; ++i) total |= std::uint32_t(set[8 + static_cast<std::uint32_t>(i)]) << (8 * i);
    if (total < 4 || total > n) {
      total = n;
      put_u32(set, 8, total);
    }
    put_u32(set, total - 4, crc32(Bytes{set.data(), n}, total - 4));
  }
  const Bytes mem{set.data(), n};
  Estimator<Bytes> e;
  const LoadStatus load = e.load(mem);
  std::vector<std::int32_t> free_kg;  // this pass's estimates that were not held
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& codes : inputs) {
      const Estimate est = e.update(codes.data());
      if (load != kLoadOk) {
        require(est.status == kStatusNoParams && est.payload_kg == 0, "a refused set gave an estimate");
        continue;
      }
      require(!(est.status & kStatusNoParams), "an accepted set reports no parameters");
      std::uint16_t rails = 0;
      for (int j = 0; j < kChannelCount; ++j)
        if (codes[static_cast<std::size_t>(j)] == 0 || codes[static_cast<std::size_t>(j)] >= kAdcMax)
          rails = static_cast<std::uint16_t>(rails | (1u << j));
      require((est.status & kStatusRailMask) == rails, "the rail bits are not those of the codes at 0 or 4095");
      if (est.status & kStatusHeld) {
        // The weighing window shows the estimate of an earlier row of this pass outside it.
        bool earlier = false;
        for (const std::int32_t kg : free_kg) earlier = earlier || kg == est.payload_kg;
        require(earlier, "a held payload is no earlier row's estimate");
      } else {
        require(est.payload_kg == static_cast<std::int32_t>(round_shift64(e.trace().payload_q4, kMassFrac)),
                "the payload is not the trace's");
        free_kg.push_back(est.payload_kg);
      }
    }
    free_kg.clear();
    e.reset();  // the filters start again from the next row, as after a power cycle
  }
  return 0;
}
