// The dynamic inverse and the multi-stage input low-pass on the simulated ATmega2560:
// bit-identical to the host build of the same core over a log and the extreme inputs,
// inside the timing budget and the part's memories (as test_firmware_avr.cpp for the
// other methods).
#include <cstdio>

#include <gtest/gtest.h>

#include "firmware_test_support.hpp"
#include "zbar/firmware/simulator.hpp"

namespace zbar::test {
namespace {

constexpr std::size_t kFlashBytes = 256 * 1024;
constexpr std::size_t kSramBytes = 8 * 1024;

void expect_identical(const std::vector<std::uint8_t>& bytes, const firmware::CodedLog& coded, const char* what) {
  const firmware::LogRun avr = firmware::run_in_simavr(firmware::default_firmware_elf(), bytes, coded);
  const firmware::LogRun host = firmware::run_on_host(bytes, coded);
  ASSERT_EQ(avr.estimates.size(), host.estimates.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < avr.estimates.size(); ++i)
    if (avr.estimates[i].payload_kg != host.estimates[i].payload_kg || avr.estimates[i].status != host.estimates[i].status) {
      if (++differ < 5)
        ADD_FAILURE() << what << " row " << i << ": AVR " << avr.estimates[i].payload_kg << " kg status "
                      << avr.estimates[i].status << ", host " << host.estimates[i].payload_kg << " kg status "
                      << host.estimates[i].status;
    }
  EXPECT_EQ(differ, 0u) << what;
  const firmware::CycleStats st = firmware::cycle_stats(avr.cycles);
  EXPECT_LE(st.max, firmware::kBudgetCycles) << what;
  EXPECT_LE(avr.resources.flash_bytes, kFlashBytes);
  EXPECT_LE(avr.resources.sram_bytes + avr.resources.stack_bytes, kSramBytes);
  ::testing::Test::RecordProperty(std::string(what) + "_cycles_max", std::to_string(st.max));
  std::printf("%s: %zu updates, cycles max %llu mean %.0f; flash %zu B, SRAM %zu B, stack %zu B\n", what,
              avr.cycles.size(), static_cast<unsigned long long>(st.max), st.mean, avr.resources.flash_bytes,
              avr.resources.sram_bytes, avr.resources.stack_bytes);
}

// A moving log, then every extreme input, then steps between opposite corners (the code
// differences' extremes).
firmware::CodedLog coded_log(const std::vector<std::uint8_t>& bytes, double payload, double phase) {
  const Model model = default_model();
  const fxcore::Params p = firmware::read_parameter_header(bytes, "<set>");
  SyntheticLogOptions o;
  o.payload_kg = payload;
  o.phase = phase;
  o.duration_s = 2.0;
  firmware::CodedLog coded = firmware::to_codes(p, log_of(model, o));
  for (const auto& c : extreme_codes(p)) coded.codes.push_back(c);
  for (int mask = 0; mask < 256; mask += 17) {
    std::array<std::uint16_t, 8> a{}, b{};
    for (int j = 0; j < 8; ++j) {
      a[j] = (mask >> j) & 1 ? 4095 : 0;
      b[j] = std::uint16_t(4095 - a[j]);
    }
    for (int k = 0; k < 3; ++k) coded.codes.push_back(a);
    for (int k = 0; k < 3; ++k) coded.codes.push_back(b);
  }
  return coded;
}

TEST(FirmwareAvrDynamic, DynamicBitIdenticalToTheHostOverALogAndExtremeInputs) {
  const Model model = default_model();
  const auto bytes = firmware::export_parameter_set(model, dynamic_model(model), firmware::ExportOptions{});
  expect_identical(bytes, coded_log(bytes, 4200.0, 0.3), "dynamic");
}

TEST(FirmwareAvrDynamic, DynamicNetBitIdenticalToTheHostOverALogAndExtremeInputs) {
  const Model model = default_model();
  const auto bytes = firmware::export_parameter_set(model, dynamic_net(model), firmware::ExportOptions{});
  expect_identical(bytes, coded_log(bytes, 2500.0, 1.7), "dynamic_net");
}

// dynamic-net with the operator's tare and span in the set (zbar export-estimator --tare):
// the offset's subtraction and the gain's product, saturating at the extreme inputs, the same
// bits on the AVR as on the host; and the host's estimates differ from the untared set's, so
// the tare is in them. The weighing window as `default` carries it, too.
TEST(FirmwareAvrDynamic, DynamicNetWithATareAndASpanBitIdenticalToTheHost) {
  const Model model = default_model();
  estimator::EstimatorModel est = dynamic_net(model);
  est.hold_bucket_mmps = 10.0;
  est.hold_after_s = 1.0;
  est.hold_release_kg = 675.0;
  firmware::ExportOptions o;
  o.boom_force_offset_N = 1641.0;
  o.boom_force_gain = 1.043;
  const auto bytes = firmware::export_parameter_set(model, est, o);
  const firmware::CodedLog coded = coded_log(bytes, 3000.0, 0.9);
  const auto untared = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const firmware::LogRun with = firmware::run_on_host(bytes, coded), without = firmware::run_on_host(untared, coded);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < with.estimates.size(); ++i)
    differ += with.estimates[i].payload_kg != without.estimates[i].payload_kg;
  EXPECT_GT(differ, with.estimates.size() / 2) << "the tare does not reach the estimates";
  expect_identical(bytes, coded, "dynamic_net_tare_span");
  o.boom_force_gain = 1.0;  // the tare alone: no product
  expect_identical(firmware::export_parameter_set(model, est, o), coded, "dynamic_net_tare");
}

// dynamic-net with the weighing window (as `default` carries it): the bucket moves in the
// synthetic log and in the corner steps, so rows are held (and released) on both. Its
// release by persistence is tight here (50 kg for 0.15 s) so that it fires on this log:
// fewer rows are held on the host than without it.
TEST(FirmwareAvrDynamic, DynamicNetWithTheWeighingWindowBitIdenticalToTheHost) {
  const Model model = default_model();
  estimator::EstimatorModel est = dynamic_net(model);
  est.hold_bucket_mmps = 10.0;
  est.hold_after_s = 1.0;
  est.hold_release_kg = 675.0;
  est.hold_persist_kg = 50.0;
  est.hold_persist_s = 0.15;
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  const firmware::CodedLog coded = coded_log(bytes, 2500.0, 1.7);
  const firmware::LogRun host = firmware::run_on_host(bytes, coded);
  std::size_t held = 0;
  for (const auto& e : host.estimates) held += (e.status & fxcore::kStatusHeld) != 0;
  EXPECT_GT(held, 0u) << "no row held: the test does not exercise the window";
  estimator::EstimatorModel without = est;
  without.hold_persist_kg = without.hold_persist_s = 0.0;
  const auto bytes_without = firmware::export_parameter_set(model, without, firmware::ExportOptions{});
  std::size_t held_without = 0;
  for (const auto& e : firmware::run_on_host(bytes_without, coded).estimates)
    held_without += (e.status & fxcore::kStatusHeld) != 0;
  EXPECT_LT(held, held_without) << "the release by persistence never fired: the test does not exercise it";
  std::printf("window: %zu of %zu rows held on the host (%zu without the release by persistence)\n", held,
              host.estimates.size(), held_without);
  expect_identical(bytes, coded, "dynamic_net_window");
}

TEST(FirmwareAvrDynamic, ThreeStageStaticBitIdenticalToTheHost) {
  const Model model = default_model();
  estimator::EstimatorModel est = firmware::static_model(model, 0.45);
  est.input_filter_order = 3;
  const auto bytes = firmware::export_parameter_set(model, est, firmware::ExportOptions{});
  expect_identical(bytes, coded_log(bytes, 3000.0, 0.9), "static_3_stage");
}

}  // namespace
}  // namespace zbar::test
