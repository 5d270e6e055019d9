// zbar export-estimator --method dynamic and --model of a dynamic-net model, then
// zbar firmware-run, scored against zbar estimate with the same method on a virtual-loader run.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "firmware_test_support.hpp"
#include "support/run_command.hpp"

namespace zbar::test {
namespace {

// The firmware's scores and zbar estimate's for the same method: the same rows, p95 within
// the core's 0.1 % of full scale.
void expect_scores_match(const TempDir& dir, const std::string& params, const std::string& log,
                         const std::string& estimate_method_args, const char* what) {
  const auto scores = dir.path() / (std::string(what) + "-scores.json");
  auto r = run_zbar("firmware-run " + params + " " + log + " --out " + (dir.path() / "fw.csv").string() + " --scores " +
                    scores.string() + " --json " + (dir.path() / (std::string(what) + "-timing.json")).string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto fw = nlohmann::json::parse(read_text(scores));
  const auto timing = nlohmann::json::parse(read_text(dir.path() / (std::string(what) + "-timing.json")));
  EXPECT_LE(timing["cycles"]["max"].get<double>(), 2400000.0);
  const auto dj = dir.path() / (std::string(what) + "-d.json");
  r = run_zbar("estimate " + log + " " + estimate_method_args + " --out " + (dir.path() / "d.csv").string() +
               " --json " + dj.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto dbl = nlohmann::json::parse(read_text(dj));
  EXPECT_EQ(fw["scores"]["all"]["rows"], dbl["scores"]["all"]["rows"]) << what;
  EXPECT_NEAR(fw["scores"]["all"]["p95_abs_error_kg"].get<double>(), dbl["scores"]["all"]["p95_abs_error_kg"].get<double>(),
              6.75)
      << what;
  std::printf("%s: firmware p95 %.1f kg, zbar estimate p95 %.1f kg, cycles max %.0f\n", what,
              fw["scores"]["all"]["p95_abs_error_kg"].get<double>(), dbl["scores"]["all"]["p95_abs_error_kg"].get<double>(),
              timing["cycles"]["max"].get<double>());
}

TEST(FirmwareCliDynamic, DynamicAndDynamicNetExportRunAndScoreLikeZbarEstimate) {
  TempDir dir;
  const auto full = dir.path() / "run.csv";
  auto r = run_zbar("simulate-run " + std::string(ZBAR_EXAMPLES_DIR) +
                    "/runs/truck-loading.toml --payload 5000 --seed 260 --out " + full.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Its first 30 s (the AVR runs at about 1 ms of simavr per update).
  const auto log = dir.path() / "run-30s.csv";
  {
    std::ifstream in(full);
    std::ofstream out(log);
    std::string line;
    for (int i = 0; i <= 2000 && std::getline(in, line); ++i) out << line << "\n";
  }

  const auto dyn = dir.path() / "dynamic.bin";
  r = run_zbar("export-estimator --method dynamic --out " + dyn.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("method dynamic"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("input low-pass 3 stages"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dynamic table link_m Q"), std::string::npos) << r.out;
  expect_scores_match(dir, dyn.string(), log.string(), "--method dynamic", "dynamic");

  const auto model = dir.path() / "dynamic-net.json";
  std::ofstream(model) << dynamic_net_json(default_model()).dump(1);
  const auto net = dir.path() / "dynamic-net.bin";
  r = run_zbar("export-estimator --model " + model.string() + " --out " + net.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("method dynamic-net"), std::string::npos) << r.out;
  expect_scores_match(dir, net.string(), log.string(), "--model " + model.string(), "dynamic-net");

  r = run_zbar("export-estimator --method dynamic-net --out " + net.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--model"), std::string::npos) << r.err;
  r = run_zbar("export-estimator --method dynamic --dynamic-nodes 1 --out " + net.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("dynamic_boom_nodes = 1"), std::string::npos) << r.err;
}

// The weighing window on the bucket (zbar estimate --hold-bucket-mmps) is in the core: a
// model that carries one exports, and firmware-run marks the held rows as zbar estimate does.
TEST(FirmwareCliDynamic, ExportCarriesTheWeighingWindowAndTheRunMarksHeldRows) {
  TempDir dir;
  nlohmann::json j = dynamic_net_json(default_model());
  j["hold_bucket_mmps"] = 10.0;
  j["hold_after_s"] = 1.0;
  j["hold_release_kg"] = 675.0;
  j["hold_persist_kg"] = 270.0;
  j["hold_persist_s"] = 1.0;
  const auto model = dir.path() / "held.json";
  std::ofstream(model) << j.dump(1);
  const auto params = dir.path() / "p.bin";
  auto r = run_zbar("export-estimator --model " + model.string() + " --out " + params.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("weighing window 10 mm/s, 67 rows, release 675 kg, or 270 kg for 67 rows"), std::string::npos)
      << r.out;
  const auto full = dir.path() / "run.csv";
  r = run_zbar("simulate-run " + std::string(ZBAR_EXAMPLES_DIR) + "/runs/truck-loading.toml --payload 5000 --seed 260 --out " +
               full.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto out = dir.path() / "fw.csv";
  r = run_zbar("firmware-run --host " + params.string() + " " + full.string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto est = dir.path() / "est.csv";
  r = run_zbar("estimate " + full.string() + " --model " + model.string() + " --out " + est.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto count = [](const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };
  const std::size_t fw_held = count(read_text(out), "held\n"), est_held = count(read_text(est), ",held\n");
  EXPECT_GT(fw_held, 0u);
  EXPECT_NEAR(double(fw_held), double(est_held), 0.02 * double(est_held) + 2.0);
  std::printf("held rows: firmware-run --host %zu, zbar estimate %zu\n", fw_held, est_held);

  // The held-out run's first 30 s (its first dump and window) on the simulated AVR: the same
  // EST.csv as the host build, bit for bit.
  const auto part = dir.path() / "run-30s.csv";
  {
    std::ifstream in(full);
    std::ofstream o(part);
    std::string line;
    for (int i = 0; i <= 2000 && std::getline(in, line); ++i) o << line << "\n";
  }
  const auto avr = dir.path() / "avr.csv", host = dir.path() / "host.csv";
  r = run_zbar("firmware-run " + params.string() + " " + part.string() + " --out " + avr.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_zbar("firmware-run --host " + params.string() + " " + part.string() + " --out " + host.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string avr_text = read_text(avr);
  EXPECT_GT(count(avr_text, "held\n"), 0u);
  EXPECT_TRUE(avr_text == read_text(host)) << "the AVR's EST.csv differs from the host build's";
}

}  // namespace
}  // namespace zbar::test
