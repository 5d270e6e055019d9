// zbar export-estimator and zbar firmware-run through the binary.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "firmware_test_support.hpp"
#include "support/run_command.hpp"

namespace zbar::test {
namespace {

TEST(FirmwareCli, ExportThenRunWritesEstimatesAndTiming) {
  TempDir dir;
  const auto params = dir.path() / "params.bin";
  const auto header = dir.path() / "params.h";
  const auto log = dir.path() / "log.csv";
  SyntheticLogOptions o;
  o.payload_kg = 3945.0;
  o.duration_s = 1.5;
  std::ofstream(log) << synthetic_log(default_model(), o);
  auto r = run_zbar("export-estimator --out " + params.string() + " --header " + header.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(read_text(header).find("zbar_estimator_params"), std::string::npos);
  const auto est = dir.path() / "est.csv";
  const auto timing = dir.path() / "timing.json";
  r = run_zbar("firmware-run " + params.string() + " " + log.string() + " --out " + est.string() +
                  " --json " + timing.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = read_text(est);
  EXPECT_EQ(csv.rfind("time_s,payload_kg,status\n", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 101);
  const auto j = nlohmann::json::parse(read_text(timing));
  for (const char* key : {"mcu", "f_cpu_hz", "updates", "cycles", "budget_cycles", "flash_bytes", "sram_bytes", "stack_bytes"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["mcu"], "atmega2560");
  EXPECT_EQ(j["f_cpu_hz"], 16000000);
  EXPECT_EQ(j["updates"], 100);
  EXPECT_EQ(j["budget_cycles"], 2400000);
  EXPECT_LE(j["cycles"]["max"].get<double>(), 2400000.0);
  EXPECT_LE(j["cycles"]["p99"].get<double>(), j["cycles"]["max"].get<double>());

  // The host build of the same core writes the same estimates.
  const auto host = dir.path() / "host.csv";
  r = run_zbar("firmware-run --host " + params.string() + " " + log.string() + " --out " + host.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_text(host), csv);
}

// thesis-eq1 exports without a model, and firmware-run scores its estimates against the log's
// truth as zbar estimate --json does (the synthetic log is exact statics, so the scores are
// the method's own: eq1 leaves out the bucket cylinder and the accelerations).
TEST(FirmwareCli, ThesisEq1ExportsAndTheRunIsScoredLikeZbarEstimate) {
  TempDir dir;
  const auto params = dir.path() / "eq1.bin";
  const auto log = dir.path() / "log.csv";
  SyntheticLogOptions o;
  o.payload_kg = 3000.0;
  o.duration_s = 6.0;
  std::ofstream(log) << synthetic_log(default_model(), o);
  auto r = run_zbar("export-estimator --method thesis-eq1 --out " + params.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("method thesis-eq1"), std::string::npos) << r.out;
  const auto scores = dir.path() / "scores.json";
  r = run_zbar("firmware-run --host " + params.string() + " " + log.string() + " --out " +
                  (dir.path() / "e.csv").string() + " --scores " + scores.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto fw = nlohmann::json::parse(read_text(scores));
  EXPECT_EQ(fw["core"], "host");
  // The set carries no full scale: without --machine the scores are of zbar-15t's, and it says
  // so; with --machine they are that machine's, the same kg.
  EXPECT_NE(r.err.find("scores in % of the embedded zbar-15t's full scale (6750 kg)"), std::string::npos) << r.err;
  EXPECT_EQ(fw["scores"]["full_scale_kg"], 6750.0);
  {
    const auto small = dir.path() / "scores-5t.json";
    const CommandResult m = run_zbar("firmware-run --host " + params.string() + " " + log.string() + " --out " +
                                     (dir.path() / "e5.csv").string() + " --scores " + small.string() + " --machine " +
                                     ZBAR_EXAMPLES_DIR "/machines/zbar-5t.toml");
    ASSERT_EQ(m.exit_code, 0) << m.err;
    EXPECT_EQ(m.err.find("embedded zbar-15t"), std::string::npos) << m.err;
    const auto fw5 = nlohmann::json::parse(read_text(small));
    EXPECT_EQ(fw5["scores"]["full_scale_kg"], 2200.0);
    EXPECT_EQ(fw5["scores"]["all"]["p95_abs_error_kg"], fw["scores"]["all"]["p95_abs_error_kg"]);
    EXPECT_NEAR(fw5["scores"]["all"]["p95_abs_error_pct_fs"].get<double>(),
                fw["scores"]["all"]["p95_abs_error_pct_fs"].get<double>() * 6750.0 / 2200.0, 1e-9);
  }
  r = run_zbar("estimate " + log.string() + " --method thesis-eq1 --out " + (dir.path() / "d.csv").string() +
                  " --json " + (dir.path() / "d.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto dbl = nlohmann::json::parse(read_text(dir.path() / "d.json"));
  // The same rows scored (settle window, segments), errors within the core's 0.1 % FS.
  EXPECT_EQ(fw["scores"]["parked"]["rows"], dbl["scores"]["parked"]["rows"]);
  EXPECT_EQ(fw["scores"]["all"]["rows"], dbl["scores"]["all"]["rows"]);
  EXPECT_NEAR(fw["scores"]["all"]["p95_abs_error_kg"].get<double>(), dbl["scores"]["all"]["p95_abs_error_kg"].get<double>(),
              6.75);
  // --scores needs the truth column.
  const auto bare = dir.path() / "bare.csv";
  std::ofstream(bare) << "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,"
                         "accel_x_mps2,accel_y_mps2\n0,1,2,3,4,5,6,7,8\n";
  r = run_zbar("firmware-run --host " + params.string() + " " + bare.string() + " --out " +
                  (dir.path() / "b.csv").string() + " --scores " + scores.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("true_payload_kg"), std::string::npos) << r.err;
}

// export-estimator --tare: the tare's offset and the span's gain in the set (read back from
// the header), the brief report saying so, the firmware's estimates moved by them; a tare of
// another design, a damaged one and one the core cannot carry are exit 2 naming the file.
TEST(FirmwareCli, ExportCarriesTheTareAndRefusesAForeignOrBadOne) {
  TempDir dir;
  const std::string hash = estimator::geometry_hash(default_model().machine());
  const auto tare = dir.write("tare.json", "{\"format\": \"zbar.estimator-tare/2\", \"machine\": {\"geometry_hash\": \"" +
                                               hash + "\"}, \"boom_force_offset_N\": 1641.25, \"boom_force_gain\": 1.04}");
  const auto params = dir.path() / "tared.bin";
  auto r = run_zbar("export-estimator --tare " + tare.string() + " --out " + params.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tare 1641.25 N, span gain 1.04"), std::string::npos) << r.out;
  const auto bytes = firmware::read_parameter_file(params.string());
  const fxcore::Params p = firmware::read_parameter_header(bytes, params.string());
  EXPECT_EQ(p.boom_force_offset_q4, 1641 * 16 + 4);
  EXPECT_NEAR(1.0 / firmware::scale_value(p.boom_force_inv_gain), 1.04, 1e-7);
  const auto plain = dir.path() / "plain.bin";
  ASSERT_EQ(run_zbar("export-estimator --out " + plain.string()).exit_code, 0);
  const auto log = dir.path() / "log.csv";
  SyntheticLogOptions o;
  o.payload_kg = 3000.0;
  o.duration_s = 1.5;
  std::ofstream(log) << synthetic_log(default_model(), o);
  ASSERT_EQ(run_zbar("firmware-run --host " + params.string() + " " + log.string() + " --out " +
                     (dir.path() / "t.csv").string()).exit_code, 0);
  ASSERT_EQ(run_zbar("firmware-run --host " + plain.string() + " " + log.string() + " --out " +
                     (dir.path() / "p.csv").string()).exit_code, 0);
  EXPECT_NE(read_text(dir.path() / "t.csv"), read_text(dir.path() / "p.csv"));

  const auto foreign = dir.write("foreign.json", "{\"format\": \"zbar.estimator-tare/1\", \"machine\": "
                                                 "{\"geometry_hash\": \"0123456789abcdef\"}, \"boom_force_offset_N\": 100}");
  r = run_zbar("export-estimator --tare " + foreign.string() + " --out " + (dir.path() / "f.bin").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("foreign.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("design"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "f.bin"));
  const auto damaged = dir.write("damaged.json", "{\"format\": \"zbar.estimator-tare/1\", \"machine\": "
                                                 "{\"geometry_hash\": \"" + hash + "\"}}");
  r = run_zbar("export-estimator --tare " + damaged.string() + " --out " + (dir.path() / "d.bin").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("damaged.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/boom_force_offset_N"), std::string::npos) << r.err;
  const auto huge = dir.write("huge.json", "{\"format\": \"zbar.estimator-tare/1\", \"machine\": "
                                           "{\"geometry_hash\": \"" + hash + "\"}, \"boom_force_offset_N\": 1e12}");
  r = run_zbar("export-estimator --tare " + huge.string() + " --out " + (dir.path() / "h.bin").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("huge.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("boom_force_offset_N"), std::string::npos) << r.err;
  r = run_zbar("export-estimator --tare " + (dir.path() / "none.json").string() + " --out " +
               (dir.path() / "n.bin").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none.json"), std::string::npos) << r.err;
}

TEST(FirmwareCli, BadInputIsExitTwoWithTheReason) {
  TempDir dir;
  const auto params = dir.path() / "params.bin";
  auto r = run_zbar("export-estimator --method default --out " + params.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--model"), std::string::npos) << r.err;
  r = run_zbar("export-estimator --nodes 1 --out " + params.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("boom_nodes = 1"), std::string::npos) << r.err;
  r = run_zbar("export-estimator --out " + (dir.path() / "missing" / "p.bin").string());
  EXPECT_EQ(r.exit_code, 2);
  r = run_zbar("export-estimator --model " + (dir.path() / "none.json").string() + " --out " + params.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none.json: cannot open the model file"), std::string::npos) << r.err;
  r = run_zbar("firmware-run --out " + (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("expected PARAMS.bin LOG.csv"), std::string::npos) << r.err;
  ASSERT_EQ(run_zbar("export-estimator --out " + params.string()).exit_code, 0);

  const auto log = dir.path() / "log.csv";
  std::ofstream(log) << "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,"
                        "accel_x_mps2,accel_y_mps2\n0,1,2,3,4,5,6,7,8\n0.015,1,2,x,4,5,6,7,8\n";
  r = run_zbar("firmware-run " + params.string() + " " + log.string() + " --out " +
                  (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(":3: column 'boom_pos_pct'"), std::string::npos) << r.err;

  const auto damaged = dir.path() / "damaged.bin";
  std::string bytes = read_text(params);
  bytes[bytes.size() / 2] = char(bytes[bytes.size() / 2] ^ 1);
  std::ofstream(damaged, std::ios::binary) << bytes;
  r = run_zbar("firmware-run " + damaged.string() + " " + log.string() + " --out " +
                  (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("checksum"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace zbar::test
