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
// One weight of a neuron's sum (zbar_layer_i16 and zbar_layer_tanh_i16): w (r17:r16, from
// flash at Z+) times x (r19:r18, from RAM at X+), signed 16 x 16, added to the int32 sum
// r25..r22; r20 is zero, r1:r0 clobbered.
#define ZBAR_MAC_WEIGHT \
  "elpm r16, Z+\n\t"  /* w low, high */ \
  "elpm r17, Z+\n\t" \
  "ld   r18, X+\n\t"  /* x low, high */ \
  "ld   r19, X+\n\t" \
  "muls r17, r19\n\t" \
  "add  r24, r0\n\t" \
  "adc  r25, r1\n\t" \
  "mul  r16, r18\n\t" \
  "add  r22, r0\n\t" \
  "adc  r23, r1\n\t" \
  "adc  r24, r20\n\t" \
  "adc  r25, r20\n\t" \
  "mulsu r17, r18\n\t" \
  "sbc  r25, r20\n\t" \
  "add  r23, r0\n\t" \
  "adc  r24, r1\n\t" \
  "adc  r25, r20\n\t" \
  "mulsu r19, r16\n\t" \
  "sbc  r25, r20\n\t" \
  "add  r23, r0\n\t" \
  "adc  r24, r1\n\t" \
  "adc  r25, r20\n\t"

// sums[o] = bias_o + sum_i w_oi x_i for o < n_out (the parameter set's layer layout: n_out
// int32 biases from bias_z, then the int16 weights row by row), all in flash page 1 (RAMPZ =
// 1, the offset is Z). avr-gcc's calling convention: bias_z r25:r24, x r23:r22, n_in r20,
// n_out r18, sums r17:r16; r2-r17 are the caller's (saved here), r1 is zero on return.
// Per weight: two ELPM Z+, two LD X+, four 8 x 8 products added at their byte
// offsets (MULSU's carry is its product's sign, borrowed from the top byte); the loop takes
// two weights per step.
extern "C" void zbar_layer_i16(uint16_t bias_z, const int16_t* x, uint8_t n_in, uint8_t n_out, int32_t* sums);
static_assert(_SFR_IO_ADDR(RAMPZ) == 0x3B, "RAMPZ's I/O address in zbar_layer_i16");
__asm__(
    ".section .text.zbar_layer_i16,\"ax\",@progbits\n"
    ".global zbar_layer_i16\n"
    ".type zbar_layer_i16, @function\n"
    "zbar_layer_i16:\n\t"
    "push r8\n\tpush r9\n\tpush r10\n\tpush r11\n\tpush r12\n\tpush r13\n\tpush r14\n\tpush r15\n\t"
    "push r16\n\tpush r17\n\t"
    "movw r14, r24\n\t"  // r15:r14 the next bias
    "movw r12, r22\n\t"  // r13:r12 x
    "mov  r10, r20\n\t"  // n_in
    "mov  r11, r18\n\t"  // neurons left
    "movw r8, r16\n\t"   // r9:r8 the next sum
    "ldi  r21, 1\n\t"
    "out  0x3b, r21\n\t"  // RAMPZ = 1
    "mov  r30, r18\n\t"   // Z = bias_z + 4 n_out: the first weight
    "clr  r31\n\t"
    "lsl  r30\n\trol  r31\n\tlsl  r30\n\trol  r31\n\t"
    "add  r30, r14\n\tadc  r31, r15\n\t"
    "clr  r20\n"           // zero for the carries
    "1:\n\t"
    "movw r26, r30\n\t"   // the sum starts at the bias
    "movw r30, r14\n\t"
    "elpm r22, Z+\n\telpm r23, Z+\n\telpm r24, Z+\n\telpm r25, Z+\n\t"
    "movw r14, r30\n\t"
    "movw r30, r26\n\t"
    "movw r26, r12\n\t"   // X = x
    "mov  r21, r10\n\t"
    "lsr  r21\n\t"        // pairs of weights; an odd one first
    "brcc 3f\n\t"
    ZBAR_MAC_WEIGHT
    "3:\n\t"
    "tst  r21\n\t"
    "breq 4f\n"
    "2:\n\t"
    ZBAR_MAC_WEIGHT
    ZBAR_MAC_WEIGHT
    "dec  r21\n\t"
    "brne 2b\n"
    "4:\n\t"
    "movw r26, r8\n\t"    // store the sum
    "st   X+, r22\n\tst   X+, r23\n\tst   X+, r24\n\tst   X+, r25\n\t"
    "movw r8, r26\n\t"
    "dec  r11\n\t"
    "breq 5f\n\t"         // (1b is beyond a branch's reach)
    "rjmp 1b\n"
    "5:\n\t"
    "clr  r1\n\t"
    "pop r17\n\tpop r16\n\tpop r15\n\tpop r14\n\tpop r13\n\tpop r12\n\tpop r11\n\tpop r10\n\t"
    "pop r9\n\tpop r8\n\t"
    "ret\n"
    ".size zbar_layer_i16, .-zbar_layer_i16\n"
    ".text\n");

// zbar_layer_i16 with each neuron's tanh at once (a tanh layer whose shift s is in 10..17,
// the exporter's e for weights up to 32 in magnitude): out[o] = tanh(round(sum_o / 2^s)) in
// Q12, the value of Estimator::tanh_layer over zbar_layer_i16's sums, without storing and
// reloading them. m = 2^(17 - s); table: the tanh table in RAM (257 entries). out must not
// be x (each neuron's output is stored before the next one reads x). Arguments as
// zbar_layer_i16 (out in r17:r16), then table r15:r14, m r12; r5-r7 saved here as well.
// The activation: the magnitude's bytes 1..3 times m give u = (|sum| >> (s - 1)) in bytes
// 2, 3 (the byte above must be 0); u + 1 < 2^16 (else the last entry), index u + 1's high
// byte, 2 (z & 127) its low byte with bit 0 cleared; t0 + ((t1 - t0) 2f + 2^7) >> 8.
extern "C" void zbar_layer_tanh_i16(uint16_t bias_z, const int16_t* x, uint8_t n_in, uint8_t n_out, int16_t* out,
                                    const int16_t* table, uint8_t m);
__asm__(
    ".section .text.zbar_layer_tanh_i16,\"ax\",@progbits\n"
    ".global zbar_layer_tanh_i16\n"
    ".type zbar_layer_tanh_i16, @function\n"
    "zbar_layer_tanh_i16:\n\t"
    "push r5\n\tpush r6\n\tpush r7\n\t"
    "push r8\n\tpush r9\n\tpush r10\n\tpush r11\n\tpush r12\n\tpush r13\n\tpush r14\n\tpush r15\n\t"
    "push r16\n\tpush r17\n\t"
    "movw r6, r14\n\t"   // r7:r6 the tanh table
    "mov  r5, r12\n\t"   // m
    "movw r14, r24\n\t"  // r15:r14 the next bias
    "movw r12, r22\n\t"  // r13:r12 x
    "mov  r10, r20\n\t"  // n_in
    "mov  r11, r18\n\t"  // neurons left
    "movw r8, r16\n\t"   // r9:r8 the next output
    "ldi  r21, 1\n\t"
    "out  0x3b, r21\n\t"  // RAMPZ = 1
    "mov  r30, r18\n\t"   // Z = bias_z + 4 n_out: the first weight
    "clr  r31\n\t"
    "lsl  r30\n\trol  r31\n\tlsl  r30\n\trol  r31\n\t"
    "add  r30, r14\n\tadc  r31, r15\n\t"
    "clr  r20\n"           // zero for the carries
    "1:\n\t"
    "movw r26, r30\n\t"   // the sum starts at the bias
    "movw r30, r14\n\t"
    "elpm r22, Z+\n\telpm r23, Z+\n\telpm r24, Z+\n\telpm r25, Z+\n\t"
    "movw r14, r30\n\t"
    "movw r30, r26\n\t"
    "movw r26, r12\n\t"   // X = x
    "mov  r21, r10\n\t"
    "lsr  r21\n\t"        // pairs of weights; an odd one first
    "brcc 3f\n\t"
    ZBAR_MAC_WEIGHT
    "3:\n\t"
    "tst  r21\n\t"
    "breq 4f\n"
    "2:\n\t"
    ZBAR_MAC_WEIGHT
    ZBAR_MAC_WEIGHT
    "dec  r21\n\t"
    "brne 2b\n"
    "4:\n\t"
    "movw r26, r30\n\t"   // X keeps the weight pointer; the sum r25..r22 -> tanh
    "bst  r25, 7\n\t"     // T: negative
    "brtc 6f\n\t"
    "com  r25\n\tcom  r24\n\tcom  r23\n\tneg  r22\n\t"
    "sbci r23, 0xFF\n\tsbci r24, 0xFF\n\tsbci r25, 0xFF\n"
    "6:\n\t"
    "mul  r23, r5\n\t"    // u = bytes 2, 3 of |sum| m
    "mov  r22, r1\n\t"
    "mul  r24, r5\n\t"
    "or   r22, r0\n\t"
    "mov  r23, r1\n\t"
    "mul  r25, r5\n\t"
    "or   r23, r0\n\t"
    "tst  r1\n\t"         // byte 4 must be 0
    "brne 8f\n\t"
    "subi r22, 0xFF\n\t"  // u + 1; C clear: u + 1 = 2^16
    "sbci r23, 0xFF\n\t"
    "brcc 8f\n\t"
    "andi r22, 0xFE\n\t"  // 2 (z & 127)
    "mov  r30, r23\n\t"   // Z = table + 2 (z >> 7)
    "clr  r31\n\t"
    "lsl  r30\n\t"
    "rol  r31\n\t"
    "add  r30, r6\n\t"
    "adc  r31, r7\n\t"
    "ld   r24, Z+\n\t"    // t0
    "ld   r25, Z+\n\t"
    "ld   r18, Z+\n\t"    // t1
    "ld   r19, Z\n\t"
    "sub  r18, r24\n\t"
    "sbc  r19, r25\n\t"
    "mul  r19, r22\n\t"
    "add  r24, r0\n\t"
    "adc  r25, r1\n\t"
    "mul  r18, r22\n\t"
    "lsl  r0\n\t"
    "adc  r24, r1\n\t"
    "adc  r25, r20\n\t"
    "rjmp 7f\n"
    "8:\n\t"              // z >= 2^15: the last entry
    "movw r30, r6\n\t"
    "subi r31, 0xFE\n\t"  // + 512 bytes: entry 256
    "ld   r24, Z+\n\t"
    "ld   r25, Z\n"
    "7:\n\t"
    "brtc 9f\n\t"
    "com  r25\n\t"
    "neg  r24\n\t"
    "sbci r25, 0xFF\n"
    "9:\n\t"
    "movw r30, r26\n\t"   // the weights again
    "movw r26, r8\n\t"    // store the output
    "st   X+, r24\n\tst   X+, r25\n\t"
    "movw r8, r26\n\t"
    "dec  r11\n\t"
    "breq 5f\n\t"
    "rjmp 1b\n"
    "5:\n\t"
    "clr  r1\n\t"
    "pop r17\n\tpop r16\n\tpop r15\n\tpop r14\n\tpop r13\n\tpop r12\n\tpop r11\n\tpop r10\n\t"
    "pop r9\n\tpop r8\n\tpop r7\n\tpop r6\n\tpop r5\n\t"
    "ret\n"
    ".size zbar_layer_tanh_i16, .-zbar_layer_tanh_i16\n"
    ".text\n");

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
  // n >= 1 words from offset into dst by ELPM Z+ (a table cell's neighbouring nodes).
  void words(uint32_t offset, int16_t* dst, uint8_t n) const {
    uint16_t z = uint16_t(offset);
    __asm__ __volatile__(
        "out  %[rampz], %[one]\n"
        "1:\n\t"
        "elpm __tmp_reg__, Z+\n\t"
        "st   X+, __tmp_reg__\n\t"
        "elpm __tmp_reg__, Z+\n\t"
        "st   X+, __tmp_reg__\n\t"
        "dec  %[n]\n\t"
        "brne 1b"
        : "+z"(z), "+x"(dst), [n] "+r"(n)
        : [rampz] "I"(_SFR_IO_ADDR(RAMPZ)), [one] "r"(uint8_t(1))
        : "memory");
  }
  // A whole layer in one call (zbar_layer_i16 above): each neuron's bias read with ELPM Z+
  // (Z swapped between the biases and the weights, which follow each other row by row),
  // the products accumulated exactly in 32 bits (the exporter bounds every sum inside int32).
  void layer_i16(uint32_t offset, const int16_t* x, uint8_t n_in, uint8_t n_out, int32_t* sums) const {
    zbar_layer_i16(uint16_t(offset), x, n_in, n_out, sums);
  }
  // A tanh layer with its activations (zbar_layer_tanh_i16 above), m = 2^(17 - shift).
  void layer_tanh_i16(uint32_t offset, const int16_t* x, uint8_t n_in, uint8_t n_out, int16_t* out,
                      const int16_t* table, uint8_t m) const {
    zbar_layer_tanh_i16(uint16_t(offset), x, n_in, n_out, out, table, m);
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
