#include "zbar/firmware/simulator.hpp"

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

extern "C" {
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>
}

#include "firmware_interface.hpp"

static_assert(offsetof(zbar::firmware::Io, payload_kg) == 20 && sizeof(zbar::firmware::Io) == 28,
              "Io must have the AVR's unpadded layout");

// simavr keeps a few small allocations of its I/O modules past avr_terminate; under the
// sanitizer build (.ci/run) LeakSanitizer would report them as ours. The hook is only read
// by LeakSanitizer and costs nothing elsewhere.
extern "C" const char* __lsan_default_suppressions() { return "leak:libsimavr\n"; }

namespace zbar::firmware {
namespace {

constexpr std::uint8_t kPaint = 0xA5;
constexpr std::uint32_t kDataOffset = 0x800000;  // avr-ld's data address space
constexpr avr_cycle_count_t kMaxCyclesPerStep = 50'000'000;

thread_local std::string* g_log = nullptr;

void quiet_logger(avr_t*, const int level, const char* format, va_list ap) {
  if (level > LOG_ERROR || !g_log) return;
  char buf[512];
  std::vsnprintf(buf, sizeof buf, format, ap);
  *g_log += buf;
}

}  // namespace

struct FirmwareSimulator::Impl {
  elf_firmware_t elf{};
  avr_t* avr = nullptr;
  std::uint32_t io_addr = 0;
  std::uint32_t paint_begin = 0;
  std::size_t param_bytes = 0;
  avr_cycle_count_t start_cycle = 0, done_cycle = 0;
  std::uint8_t last_marker = 0;
  std::uint32_t markers = 0;
  std::string log;

  static void on_gpior0(avr_t* avr, avr_io_addr_t addr, std::uint8_t v, void* param) {
    auto* self = static_cast<Impl*>(param);
    avr->data[addr] = v;
    if (v == kMarkerStart) self->start_cycle = avr->cycle;
    if (v == kMarkerDone) self->done_cycle = avr->cycle;
    self->last_marker = v;
    ++self->markers;
  }

  std::uint32_t symbol(const char* name) const {
    for (std::uint32_t i = 0; i < elf.symbolcount; ++i)
      if (std::strcmp(elf.symbol[i]->symbol, name) == 0) return elf.symbol[i]->addr;
    throw std::runtime_error(std::string("firmware ELF: no symbol '") + name + "'");
  }

  // Runs until the firmware writes `marker` to GPIOR0.
  void run_to(std::uint8_t marker, const char* what) {
    const avr_cycle_count_t limit = avr->cycle + kMaxCyclesPerStep;
    const std::uint32_t seen = markers;
    while (!(markers != seen && last_marker == marker)) {
      const int state = avr_run(avr);
      if (state == cpu_Done || state == cpu_Crashed)
        throw std::runtime_error(std::string("firmware stopped (") + (state == cpu_Done ? "done" : "crashed") +
                                 ") before " + what + (log.empty() ? "" : ": " + log));
      if (avr->cycle > limit) throw std::runtime_error(std::string("firmware did not reach ") + what);
    }
  }
  void put16(std::uint32_t at, std::uint16_t v) {
    avr->data[at] = std::uint8_t(v & 0xFF);
    avr->data[at + 1] = std::uint8_t(v >> 8);
  }
  std::uint16_t get16(std::uint32_t at) const { return std::uint16_t(avr->data[at] | (avr->data[at + 1] << 8)); }
};

FirmwareSimulator::FirmwareSimulator(const std::string& elf_path, const std::vector<std::uint8_t>& parameter_set)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  g_log = &s.log;
  avr_global_logger_set(quiet_logger);
  if (elf_path.empty()) throw std::runtime_error("no firmware ELF (this build found no avr-g++; pass --elf)");
  if (elf_read_firmware(elf_path.c_str(), &s.elf) != 0)
    throw std::runtime_error("cannot read the firmware ELF '" + elf_path + "'");
  s.avr = avr_make_mcu_by_name(kMcu);
  if (!s.avr) throw std::runtime_error(std::string("simavr has no ") + kMcu);
  avr_init(s.avr);
  s.avr->log = LOG_ERROR;
  s.avr->frequency = kFrequencyHz;
  avr_load_firmware(s.avr, &s.elf);
  s.avr->frequency = kFrequencyHz;

  const std::uint32_t params_addr = s.symbol("zbar_params");
  if (params_addr != kParamsFlashAddress)
    throw std::runtime_error("firmware ELF: zbar_params at 0x" + std::to_string(params_addr) +
                             ", the interface says 0x10000");
  if (parameter_set.size() > kParamsCapacity)
    throw std::runtime_error("parameter set of " + std::to_string(parameter_set.size()) + " bytes exceeds the " +
                             std::to_string(kParamsCapacity) + "-byte flash region");
  if (kParamsFlashAddress + kParamsCapacity > s.avr->flashend + 1u)
    throw std::runtime_error("flash region beyond the MCU's flash");
  std::memset(s.avr->flash + kParamsFlashAddress, 0xFF, kParamsCapacity);  // erased flash
  std::memcpy(s.avr->flash + kParamsFlashAddress, parameter_set.data(), parameter_set.size());
  s.param_bytes = parameter_set.size();

  s.io_addr = s.symbol("zbar_io") - kDataOffset;
  s.paint_begin = s.symbol("_end") - kDataOffset;
  if (s.paint_begin >= s.avr->ramend) throw std::runtime_error("firmware ELF: no free SRAM above .bss");
  // Paint the free SRAM: whatever the stack writes there is its depth.
  for (std::uint32_t a = s.paint_begin; a <= s.avr->ramend; ++a) s.avr->data[a] = kPaint;
  avr_register_io_write(s.avr, kGpior0DataAddress, &Impl::on_gpior0, &s);
  s.run_to(kMarkerReady, "its ready marker");
  load_status_ = fxcore::LoadStatus(s.avr->data[s.io_addr + offsetof(Io, load_status)]);
}

FirmwareSimulator::~FirmwareSimulator() {
  if (impl_ && impl_->avr) {
    avr_terminate(impl_->avr);
    std::free(impl_->avr);
  }
  if (impl_) {
    for (std::uint32_t i = 0; i < impl_->elf.symbolcount; ++i) std::free(impl_->elf.symbol[i]);
    std::free(impl_->elf.symbol);
    std::free(impl_->elf.flash);
    std::free(impl_->elf.eeprom);
    std::free(impl_->elf.fuse);
  }
  g_log = nullptr;
}

fxcore::Estimate FirmwareSimulator::update(const std::array<std::uint16_t, 8>& codes, std::uint64_t& cycles) {
  Impl& s = *impl_;
  for (int j = 0; j < 8; ++j) s.put16(std::uint32_t(s.io_addr + offsetof(Io, codes) + 2u * std::size_t(j)), codes[j]);
  const std::uint16_t request = std::uint16_t(s.get16(s.io_addr + offsetof(Io, done)) + 1);
  s.put16(s.io_addr + offsetof(Io, request), request);
  s.run_to(kMarkerDone, "the end of an update");
  cycles = s.done_cycle - s.start_cycle;
  // Let the firmware acknowledge (a few instructions) so the next request starts clean.
  const avr_cycle_count_t limit = s.avr->cycle + 1000;
  while (s.get16(s.io_addr + offsetof(Io, done)) != request) {
    avr_run(s.avr);
    if (s.avr->cycle > limit) throw std::runtime_error("firmware did not acknowledge an update");
  }
  fxcore::Estimate e;
  std::uint32_t kg = 0;
  for (int i = 0; i < 4; ++i) kg |= std::uint32_t(s.avr->data[s.io_addr + offsetof(Io, payload_kg) + i]) << (8 * i);
  e.payload_kg = std::int32_t(kg);
  e.status = s.get16(s.io_addr + offsetof(Io, status));
  return e;
}

FirmwareResources FirmwareSimulator::resources() const {
  const Impl& s = *impl_;
  FirmwareResources r;
  r.flash_bytes = s.elf.flashsize + s.param_bytes;
  r.sram_bytes = s.elf.datasize + s.elf.bsssize;
  std::uint32_t a = s.paint_begin;
  while (a <= s.avr->ramend && s.avr->data[a] == kPaint) ++a;
  r.stack_bytes = s.avr->ramend + 1u - a;
  return r;
}

std::string default_firmware_elf() {
#ifdef ZBAR_FIRMWARE_ELF
  return ZBAR_FIRMWARE_ELF;
#else
  return {};
#endif
}

}  // namespace zbar::firmware
