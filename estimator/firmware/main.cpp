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

// The parameter set, read from far flash (the region lies above 64 KiB).
struct FarFlash {
  uint8_t byte(uint32_t offset) const { return pgm_read_byte_far(zbar::firmware::kParamsFlashAddress + offset); }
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
