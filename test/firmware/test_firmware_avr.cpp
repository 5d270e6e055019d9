// The firmware on the simulated ATmega2560: bit-identical to the host build of the same
// core, inside the timing budget and the part's memories.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

#include "firmware_test_support.hpp"
#include "zbar/firmware/simulator.hpp"

namespace zbar::test {
namespace {

constexpr std::size_t kFlashBytes = 256 * 1024;
constexpr std::size_t kSramBytes = 8 * 1024;

std::string elf() { return firmware::default_firmware_elf(); }

void expect_identical(const std::vector<std::uint8_t>& bytes, const firmware::CodedLog& coded, const char* what) {
  const firmware::LogRun avr = firmware::run_in_simavr(elf(), bytes, coded);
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
  EXPECT_GT(avr.resources.stack_bytes, 0u);
  ::testing::Test::RecordProperty(std::string(what) + "_cycles_max", std::to_string(st.max));
  std::printf("%s: %zu updates, cycles max %llu mean %.0f; flash %zu B, SRAM %zu B, stack %zu B\n", what,
              avr.cycles.size(), static_cast<unsigned long long>(st.max), st.mean, avr.resources.flash_bytes,
              avr.resources.sram_bytes, avr.resources.stack_bytes);
}

firmware::CodedLog coded_log(const std::vector<std::uint8_t>& bytes, double payload, double phase, double seconds) {
  const Model model = default_model();
  const fxcore::Params p = firmware::read_parameter_header(bytes, "<set>");
  SyntheticLogOptions o;
  o.payload_kg = payload;
  o.phase = phase;
  o.duration_s = seconds;
  firmware::CodedLog coded = firmware::to_codes(p, log_of(model, o));
  // Then every extreme input: all codes at 0 and 4095, and the table corners.
  for (const auto& c : extreme_codes(p)) coded.codes.push_back(c);
  return coded;
}

TEST(FirmwareAvr, StaticBitIdenticalToTheHostOverALogAndExtremeInputs) {
  const Model model = default_model();
  for (bool accel : {true, false}) {
    const auto bytes = static_params(model, accel);
    expect_identical(bytes, coded_log(bytes, 4200.0, 0.7, 2.0), accel ? "static" : "static_g");
  }
}

TEST(FirmwareAvr, NetworkBitIdenticalToTheHostOverALogAndExtremeInputs) {
  const Model model = default_model();
  const auto bytes = firmware::export_parameter_set(model, residual_network(model), firmware::ExportOptions{});
  expect_identical(bytes, coded_log(bytes, 2500.0, 1.9, 2.0), "network");
}

TEST(FirmwareAvr, ThesisEq1AndAnEq1NetworkBitIdenticalToTheHostOverALogAndExtremeInputs) {
  const Model model = default_model();
  const auto eq1 = eq1_params(model);
  expect_identical(eq1, coded_log(eq1, 3100.0, 0.4, 2.0), "thesis-eq1");
  const auto hybrid = firmware::export_parameter_set(model, hybrid_network(model), firmware::ExportOptions{});
  expect_identical(hybrid, coded_log(hybrid, 5200.0, 1.3, 2.0), "hybrid_network");
}

// The tanh activation's byte alignments on the AVR: a layer's shift s selects which bytes of
// the sum hold the table index (c = (s + 6) / 8, one asm block each; s in 10..17 fused with the
// dot products). The seeded hybrid network with its weights scaled so that the exporter picks
// s = 1 and s = 10..17 (c = 0, 2), then s = 2..9 and s = 18 (c = 1, 3).
TEST(FirmwareAvr, TanhLayersOfEveryShiftAlignmentBitIdenticalToTheHost) {
  const Model model = default_model();
  // {the first layer's large weight, the factor of the second layer's weights}
  const std::pair<double, double> scales[] = {{12000.0, 1.0}, {200.0, 0.02}};
  const std::pair<int, int> c_expected[] = {{0, 2}, {1, 3}};
  for (int v = 0; v < 2; ++v) {
    nlohmann::json j = hybrid_network_json(model);
    // The first layer: one large weight sets its shift, its other neurons' sums stay inside
    // the table (saturated sums would not exercise the interpolation); the second: all scaled.
    j["layers"][0]["weights"][0][0] = scales[v].first;
    for (auto& row : j["layers"][1]["weights"])
      for (auto& w : row) w = w.get<double>() * scales[v].second;
    const auto bytes = firmware::export_parameter_set(
        model, estimator::parse_model_json(j.dump(1), "<scaled network>"), firmware::ExportOptions{});
    const fxcore::Params p = firmware::read_parameter_header(bytes, "<set>");
    std::size_t at = p.network_offset;
    for (int l = 0; l < 2; ++l) {
      const int n_in = bytes.at(at), n_out = bytes.at(at + 1), shift = bytes.at(at + 3);
      EXPECT_EQ((shift + 6) / 8, l == 0 ? c_expected[v].first : c_expected[v].second) << "layer " << l << " shift " << shift;
      at += 4u + 4u * std::size_t(n_out) + 2u * std::size_t(n_out) * std::size_t(n_in);
    }
    expect_identical(bytes, coded_log(bytes, 3700.0, 0.9, 1.0), v == 0 ? "tanh_shift_c0_c2" : "tanh_shift_c1_c3");
  }
}

TEST(FirmwareAvr, RefusesADamagedParameterSet) {
  const Model model = default_model();
  auto bytes = static_params(model);
  bytes[bytes.size() / 2] ^= 0x01;
  firmware::FirmwareSimulator sim(elf(), bytes);
  EXPECT_EQ(sim.load_status(), fxcore::kLoadBadChecksum);
  std::uint64_t cycles = 0;
  EXPECT_EQ(sim.update({1, 2, 3, 4, 5, 6, 7, 8}, cycles).status, fxcore::kStatusNoParams);
}

}  // namespace
}  // namespace zbar::test
