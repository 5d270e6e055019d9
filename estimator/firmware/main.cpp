// zbar estimator firmware for the ATmega2560: loads the parameter set from its flash region,
// then serves one update per request from the host (see firmware_interface.hpp).
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <stdint.h>

#include "firmware_interface.hpp"
#include "zbar/estimator_core/estimator.hpp"

namespace {

// The flash region the loader fills; its contents here are a placeholder (an invalid set).
}  // namespace
extern "C" {
extern const uint8_t zbar_params[zbar::firmware::kParamsCapacity];
__attribute__((section(".zbar_params"), used)) const uint8_t zbar_params[zbar::firmware::kParamsCapacity] = {0};
}
namespace {

// The parameter set, read from far flash. The region lies in the second 64 KiB page of
// flash (RAMPZ = 1), so an offset into it is the Z pointer itself: no 32-bit address
// arithmetic per read, and sequential reads post-increment Z.
static_assert(zbar::firmware::kParamsFlashAddress == 0x10000ul &&
                  zbar::firmware::kParamsFlashAddress + zbar::firmware::kParamsCapacity <= 0x20000ul,
              "the reads below assume the region inside flash page 1");
struct FarFlash {
  uint8_t byte(uint32_t offset) const {
    uint8_t r;
    uint16_t z = uint16_t(offset);
    __asm__ __volatile__("out %[rampz], %[one]\n\telpm %[r], Z"
                         : [r] "=r"(r)
                         : "z"(z), [rampz] "I"(_SFR_IO_ADDR(RAMPZ)), [one] "r"(uint8_t(1)));
    return r;
  }
  uint16_t word(uint32_t offset) const {
    uint16_t r;
    uint16_t z = uint16_t(offset);
    __asm__ __volatile__("out %[rampz], %[one]\n\telpm %A[r], Z+\n\telpm %B[r], Z"
                         : [r] "=&r"(r), "+z"(z)
                         : [rampz] "I"(_SFR_IO_ADDR(RAMPZ)), [one] "r"(uint8_t(1)));
    return r;
  }
  // acc + sum w_i x_i (mod 2^32, which is the exact sum: the exporter bounds it inside
  // int32): per term the signed 16 x 16 product from four 8 x 8 hardware products, each
  // added at its byte offset (MULSU's carry is its product's sign, borrowed from the top byte).
  int32_t dot_i16(uint32_t offset, const int16_t* x, uint8_t n, int32_t acc) const {
    uint16_t z = uint16_t(offset);
    uint8_t wl, wh, xl, xh, zero;
    __asm__ __volatile__(
        "out  %[rampz], %[one]\n\t"
        "clr  %[zero]\n"
        "1:\n\t"
        "elpm %[wl], Z+\n\t"
        "elpm %[wh], Z+\n\t"
        "ld   %[xl], X+\n\t"
        "ld   %[xh], X+\n\t"
        "muls %[wh], %[xh]\n\t"
        "add  %C[acc], r0\n\t"
        "adc  %D[acc], r1\n\t"
        "mul  %[wl], %[xl]\n\t"
        "add  %A[acc], r0\n\t"
        "adc  %B[acc], r1\n\t"
        "adc  %C[acc], %[zero]\n\t"
        "adc  %D[acc], %[zero]\n\t"
        "mulsu %[wh], %[xl]\n\t"
        "sbc  %D[acc], %[zero]\n\t"
        "add  %B[acc], r0\n\t"
        "adc  %C[acc], r1\n\t"
        "adc  %D[acc], %[zero]\n\t"
        "mulsu %[xh], %[wl]\n\t"
        "sbc  %D[acc], %[zero]\n\t"
        "add  %B[acc], r0\n\t"
        "adc  %C[acc], r1\n\t"
        "adc  %D[acc], %[zero]\n\t"
        "dec  %[n]\n\t"
        "brne 1b\n\t"
        "clr  __zero_reg__"
        : [acc] "+r"(acc), "+z"(z), "+x"(x), [n] "+r"(n), [wl] "=&a"(wl), [wh] "=&a"(wh), [xl] "=&a"(xl),
          [xh] "=&a"(xh), [zero] "=&r"(zero)
        : [rampz] "I"(_SFR_IO_ADDR(RAMPZ)), [one] "r"(uint8_t(1))
        : "r0", "memory");
    return acc;
  }
};

FarFlash flash;
zbar::fxcore::Estimator<FarFlash> estimator;

}  // namespace

extern "C" {
volatile zbar::firmware::Io zbar_io;
}

int main() {
  const zbar::fxcore::LoadStatus loaded = estimator.load(flash);
  zbar_io.load_status = uint8_t(loaded);
  GPIOR0 = zbar::firmware::kMarkerReady;
  for (;;) {
    while (zbar_io.request == zbar_io.done) {
    }
    GPIOR0 = zbar::firmware::kMarkerStart;
    uint16_t codes[8];
    for (uint8_t i = 0; i < 8; ++i) codes[i] = zbar_io.codes[i];
    const zbar::fxcore::Estimate e = estimator.update(codes);
    zbar_io.payload_kg = e.payload_kg;
    zbar_io.status = e.status;
    GPIOR0 = zbar::firmware::kMarkerDone;
    zbar_io.done = zbar_io.request;
  }
}
