// zbar estimate, train and ambiguity through the built binary: exit codes, messages, files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "estimator/synthetic_log.hpp"
#include "support/run_command.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace {

namespace fs = std::filesystem;
using zbar::test::run_command;
using zbar::test::TempDir;

zbar::test::CommandResult zbar_cli(const std::string& args) {
  return zbar::test::run_zbar(args);
}

// A held machine swept over the boom stroke; the load changes from `kg` to `kg2` at 20 s.
std::string sweep_csv(double kg, double kg2, double seconds, bool accel = true) {
  const zbar::Model model = zbar::default_model();
  std::string csv = "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct";
  csv += accel ? ",accel_x_mps2,accel_y_mps2,true_payload_kg\n" : ",true_payload_kg\n";
  char line[256];
  for (int i = 0; i * 0.015 < seconds; ++i) {
    const double t = i * 0.015, payload = t < 20.0 ? kg : kg2;
    const auto r = zbar::test::held_row(model, 1500.0 + 300.0 * std::sin(0.3 * t), 1500.0, payload);
    int n = std::snprintf(line, sizeof line, "%.3f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f", t, r.boom_rod_kPa, r.boom_head_kPa,
                          r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa, r.bucket_pos_pct);
    if (accel) n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ",0,9.80665");
    std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ",%.1f\n", payload);
    csv += line;
  }
  return csv;
}

TEST(EstimateCli, StaticFollowsALoadChangeAndWritesOneRowPerLogRow) {
  TempDir dir;
  const auto log = dir.write("run.csv", sweep_csv(2000.0, 5000.0, 40.0));
  const auto r = zbar_cli("estimate " + log.string() + " --out " + (dir.path() / "est.csv").string() + " --json " +
                          (dir.path() / "s.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string est = zbar::test::read_text(dir.path() / "est.csv");
  EXPECT_EQ(est.substr(0, est.find('\n')), "time_s,payload_kg,status");
  EXPECT_EQ(std::count(est.begin(), est.end(), '\n'), 1 + static_cast<long>(40.0 / 0.015) + 1);
  EXPECT_EQ(est.find("nan"), std::string::npos);
  const auto j = nlohmann::json::parse(zbar::test::read_text(dir.path() / "s.json"));
  // Exact statics, a 1 Hz input filter: scored outside the 3 s after the change, the error is
  // only the filter's lag on the sweep.
  EXPECT_LT(j["scores"]["parked"]["p95_abs_error_kg"].get<double>(), 10.0);
  EXPECT_GT(j["scores"]["rows_settling_after_change"].get<int>(), 300);
}

TEST(EstimateCli, ReportIsDrawnFromTheSummaryAndZbarReportRedrawsIt) {
  TempDir dir;
  const auto log = dir.write("run.csv", sweep_csv(2000.0, 5000.0, 30.0));
  const fs::path summary = dir.path() / "s.json", first = dir.path() / "page", again = dir.path() / "again";
  auto r = zbar_cli("estimate " + log.string() + " --out " + (dir.path() / "est.csv").string() + " --json " +
                    summary.string() + " --report " + first.string() + " --no-pdf");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("report written: " + (first / "index.html").string()), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(zbar::test::read_text(summary));
  EXPECT_EQ(j["format"], "zbar.estimate-summary/1");
  EXPECT_EQ(j["series"]["time_s"].size(), j["rows"].get<std::size_t>());
  EXPECT_TRUE(fs::is_regular_file(first / "figures" / "estimate_over_time.png"));
  EXPECT_TRUE(fs::is_regular_file(first / "figures" / "error_histograms.svg"));
  EXPECT_FALSE(fs::exists(first / "figures" / "estimate_over_time.pdf"));
  r = zbar_cli("report " + summary.string() + " --out " + again.string() + " --no-pdf");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(zbar::test::read_text(again / "index.html"), zbar::test::read_text(first / "index.html"));
  // A summary whose series was cut short is refused by zbar report, naming the pointer.
  auto cut = nlohmann::ordered_json::parse(zbar::test::read_text(summary));
  cut["series"]["boom_pos_pct"].erase(0);
  const auto bad = dir.write("cut.json", cut.dump());
  r = zbar_cli("report " + bad.string() + " --out " + (dir.path() / "cut").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cut.json: /series/boom_pos_pct: has "), std::string::npos) << r.err;
}

TEST(EstimateCli, ReportWithoutTruthAndOutputsCheckedBeforeAnyWork) {
  TempDir dir;
  std::string csv = sweep_csv(2000.0, 2000.0, 10.0, false);
  // Drop the truth column: the page shows the estimate and says there is nothing to score.
  std::string bare;
  for (std::size_t at = 0; at < csv.size();) {
    const std::size_t end = csv.find('\n', at);
    const std::string line = csv.substr(at, end - at);
    bare += line.substr(0, line.rfind(',')) + "\n";
    at = end + 1;
  }
  const auto log = dir.write("bare.csv", bare);
  const fs::path out = dir.path() / "est.csv";
  auto r = zbar_cli("estimate " + log.string() + " --out " + out.string() + " --report " + (dir.path() / "p").string() +
                    " --no-pdf");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(zbar::test::read_text(dir.path() / "p" / "index.html").find("there is no truth to score against"),
            std::string::npos);
  fs::remove(out);
  // --report on a file, --json on the log itself: exit 2 before anything is written.
  const auto file = dir.write("a-file", "x");
  r = zbar_cli("estimate " + log.string() + " --out " + out.string() + " --report " + file.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --report"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = zbar_cli("estimate " + log.string() + " --out " + out.string() + " --json " + log.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --json"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(EstimateCli, BadInputIsExitTwoWithFileLineAndColumn) {
  TempDir dir;
  std::string csv = sweep_csv(1000.0, 1000.0, 1.0);
  const auto second = csv.find('\n', csv.find('\n') + 1);
  csv.insert(second + 1, "0.0075,1,2,x,4,5,6,0,9.8,1000\n");  // line 3
  const auto log = dir.write("bad.csv", csv);
  const std::string out = (dir.path() / "est.csv").string();
  auto r = zbar_cli("estimate " + log.string() + " --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.csv:3: column 'boom_pos_pct': value 'x'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = zbar_cli("estimate " + log.string() + " --out " + out + " --skip-bad-rows --json " +
               (dir.path() / "s.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped " + log.string() + ":3: column 'boom_pos_pct'"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(zbar::test::read_text(dir.path() / "s.json"));
  ASSERT_EQ(j["skipped_rows"].size(), 1u);
  EXPECT_EQ(j["skipped_rows"][0]["line"], 3);
  r = zbar_cli("estimate " + log.string() + " --out " + out + " --method ann3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("needs --model"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + log.string() + " --out /nonexistent-dir/est.csv");
  EXPECT_EQ(r.exit_code, 2);
}

// Train a tiny network, estimate with it; the model refuses another design and a second
// method beside it.
TEST(EstimateCli, TrainThenEstimateAndRefuseAnotherDesign) {
  TempDir dir;
  const auto a = dir.write("a.csv", sweep_csv(0.0, 3000.0, 40.0));
  const auto b = dir.write("b.csv", sweep_csv(5000.0, 1500.0, 40.0));
  const std::string model = (dir.path() / "m.json").string();
  auto r = zbar_cli("train " + a.string() + " " + b.string() + " --method ann3 --hidden 3 --max-iterations 15 "
                    "--max-rows 1500 --out " + model + " --json " + (dir.path() / "t.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto m = nlohmann::json::parse(zbar::test::read_text(model));
  EXPECT_EQ(m["format"], "zbar.estimator-model/1");
  EXPECT_EQ(m["method"], "ann3");
  EXPECT_EQ(m["layers"].size(), 2u);
  r = zbar_cli("estimate " + a.string() + " --model " + model + " --out " + (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + model + " --method static --out " +
               (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ann3 model"), std::string::npos) << r.err;
  std::string other = std::string(zbar::default_machine_text());
  other.replace(other.find("F = [2874.7, 0.0]"), 17, "F = [2880.0, 0.0]");
  const auto machine = dir.write("other.toml", other);
  r = zbar_cli("estimate " + machine.string() + " " + a.string() + " --model " + model + " --out " +
               (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("JSON pointer '/machine/geometry_hash'"), std::string::npos) << r.err;
  // A log without the accelerometer cannot feed a method that reads it.
  const auto bare = dir.write("bare.csv", sweep_csv(0.0, 3000.0, 30.0, false));
  r = zbar_cli("train " + bare.string() + " --method hybrid-accel --out " + model);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("accel_x_mps2"), std::string::npos) << r.err;
}

// zbar train --ensemble K stores one network of K x the hidden widths, which zbar estimate
// and zbar export-estimator (the fixed-point core's parameter set) take as any other; the
// ensemble's options name the offending value (exit 2).
TEST(EstimateCli, EnsembleTrainsOneWiderNetworkAndOptionsAreChecked) {
  TempDir dir;
  const auto a = dir.write("a.csv", sweep_csv(0.0, 3000.0, 40.0));
  const auto b = dir.write("b.csv", sweep_csv(5000.0, 1500.0, 40.0));
  const std::string model = (dir.path() / "m.json").string();
  const std::string common = "train " + a.string() + " " + b.string() + " --max-iterations 10 --max-rows 1500 --out " + model;
  auto r = zbar_cli(common + " --ensemble 2 --weight-decay 1e-4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("seeds kept: 1 2"), std::string::npos) << r.out;
  const auto m = nlohmann::json::parse(zbar::test::read_text(model));
  ASSERT_EQ(m["layers"].size(), 2u);
  EXPECT_EQ(m["layers"][0]["weights"].size(), 8u);  // 2 x default's 4 hidden units
  EXPECT_EQ(m["training"]["ensemble"], 2);
  EXPECT_EQ(m["training"]["weight_decay"], 1e-4);
  r = zbar_cli("estimate " + a.string() + " --model " + model + " --out " + (dir.path() / "e.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("export-estimator --model " + model + " --nodes 3 --dynamic-nodes 3 --out " +
               (dir.path() / "p.bin").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const auto& [option, message] :
       {std::pair<std::string, std::string>{"--ensemble 0", "option --ensemble: 0 networks"},
        {"--ensemble 9", "option --ensemble: 9 networks"},
        {"--ensemble 3 --seed-candidates 2", "option --seed-candidates: 2;"},
        {"--weight-decay -1", "option --weight-decay: -1"},
        {"--weight-decay 2", "option --weight-decay: 2"},
        // The widths are checked before the logs are read, and a too wide ensemble names the
        // option that was given: --hidden for default's own two networks, else --ensemble.
        {"--hidden 200", "option --hidden: 2 networks (the method's own ensemble) of 200 units make a layer of 400"},
        {"--ensemble 3 --hidden 100", "option --ensemble: 3 networks of 100 units make a layer of 300"},
        {"--method dynamic-net --hidden 300", "option --hidden: layer width 300 must be 1 to 256"},
        {"--hidden 4,0", "option --hidden: layer width 0 must be 1 to 256"}}) {
    r = zbar_cli(common + " " + option);
    EXPECT_EQ(r.exit_code, 2) << option;
    EXPECT_NE(r.err.find(message), std::string::npos) << option << ": " << r.err;
  }
}

// A model that carries a weighing window takes --hold-after-s and --hold-release-kg alone
// (each replaces its own field); a model without one refuses them, and a bad value is
// named as the user wrote it.
TEST(EstimateCli, WindowOptionsAdjustAModelsOwnWindow) {
  TempDir dir;
  const auto a = dir.write("a.csv", sweep_csv(0.0, 3000.0, 40.0));
  const auto b = dir.write("b.csv", sweep_csv(5000.0, 1500.0, 40.0));
  const std::string windowed = (dir.path() / "w.json").string();
  const std::string plain = (dir.path() / "p.json").string();
  const std::string est = (dir.path() / "e.csv").string();
  auto r = zbar_cli("train " + a.string() + " " + b.string() + " --method ann3 --hidden 3 --max-iterations 5 "
                    "--max-rows 1500 --hold-bucket-mmps 10 --out " + windowed);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(nlohmann::json::parse(zbar::test::read_text(windowed))["hold_bucket_mmps"].get<double>(), 0.0);
  r = zbar_cli("train " + a.string() + " " + b.string() + " --method ann3 --hidden 3 --max-iterations 5 "
               "--max-rows 1500 --out " + plain);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-after-s 0.5 --hold-release-kg 300 --out " + est);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + plain + " --hold-after-s 0.5 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the model has no weighing window"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-release-kg -5 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-release-kg: -5:"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-after-s 1e-9 --hold-release-kg 0 --out " + est);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-after-s 61 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-after-s: 61:"), std::string::npos) << r.err;
  // The release by persistence: set, off with either at 0, refused without a window and named.
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-persist-kg 200 --hold-persist-s 0.5 --out " + est);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-persist-s 0 --out " + est);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + plain + " --hold-persist-kg 200 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-persist-kg: needs --hold-bucket-mmps"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-persist-kg -3 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-persist-kg: -3:"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-persist-s 61 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-persist-s: 61:"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + a.string() + " --model " + windowed + " --hold-bucket-mmps 0 --hold-persist-s 1 --out " + est);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-persist-s: no weighing window"), std::string::npos) << r.err;
  r = zbar_cli("train " + a.string() + " " + b.string() + " --method ann3 --hidden 3 --max-iterations 5 "
               "--max-rows 1500 --hold-persist-kg 100 --out " + plain);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-persist-kg: no weighing window"), std::string::npos) << r.err;
  r = zbar_cli("train " + a.string() + " " + b.string() + " --method ann3 --hidden 3 --max-iterations 5 "
               "--max-rows 1500 --hold-bucket-mmps 10 --hold-persist-kg 150 --hold-persist-s 0.75 --out " + windowed);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto trained = nlohmann::json::parse(zbar::test::read_text(windowed));
  EXPECT_EQ(trained["hold_persist_kg"].get<double>(), 150.0);
  EXPECT_EQ(trained["hold_persist_s"].get<double>(), 0.75);
}

TEST(AmbiguityCli, FindsTheNonUniquePairByLine) {
  TempDir dir;
  std::string csv = "x,y,product\n";
  for (int a = 0; a <= 10; ++a)
    for (int b = 0; b <= 10; ++b) csv += std::to_string(a) + "," + std::to_string(b) + "," + std::to_string(a * b) + "\n";
  csv += "5,5,50\n";
  const auto data = dir.write("xy.csv", csv);
  const auto r = zbar_cli("ambiguity " + data.string() + " --inputs x,y --output product --json " +
                          (dir.path() / "a.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lines 62 and 123"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(zbar::test::read_text(dir.path() / "a.json"));
  EXPECT_EQ(j["pair_count"], 1);
  const auto bad = zbar_cli("ambiguity " + data.string() + " --inputs x,z --output product");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("column 'z'"), std::string::npos) << bad.err;
}

// The tare end to end: a held, empty log read 300 kPa high on the boom heads gives a tare that
// brings the estimate of a loaded log with the same offset back; a moving boom is refused
// with its file line, a tare file that is not one names its pointer.
TEST(EstimateCli, TareMeasuresTheOffsetAndEstimateUsesIt) {
  TempDir dir;
  const zbar::Model model = zbar::default_model();
  auto held_csv = [&](double kg, double swing_mm) {
    std::string csv =
        "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
        "accel_y_mps2,true_payload_kg\n";
    char line[256];
    for (int i = 0; i < 1400; ++i) {
      const double t = i * 0.015;
      const auto r = zbar::test::held_row(model, 1400.0 + swing_mm * std::sin(t), 1500.0, kg);
      std::snprintf(line, sizeof line, "%.3f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,0,9.80665,%.1f\n", t, r.boom_rod_kPa,
                    r.boom_head_kPa + 300.0, r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa, r.bucket_pos_pct, kg);
      csv += line;
    }
    return csv;
  };
  const auto empty = dir.write("empty.csv", held_csv(0.0, 0.0));
  const auto loaded = dir.write("loaded.csv", held_csv(4000.0, 0.0));
  const auto tare = dir.path() / "tare.json";
  auto r = zbar_cli("tare " + empty.string() + " --out " + tare.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto t = nlohmann::json::parse(zbar::test::read_text(tare));
  EXPECT_EQ(t["format"], "zbar.estimator-tare/1");
  EXPECT_GT(t["boom_force_offset_N"].get<double>(), 1000.0);
  for (const std::string& tare_option : {std::string(), " --tare " + tare.string()}) {
    r = zbar_cli("estimate " + loaded.string() + " --method dynamic --out " + (dir.path() / "e.csv").string() +
                 " --json " + (dir.path() / "s.json").string() + tare_option);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto s = nlohmann::json::parse(zbar::test::read_text(dir.path() / "s.json"));
    const double mean = s["scores"]["parked"]["mean_error_kg"].get<double>();
    if (tare_option.empty()) EXPECT_GT(mean, 20.0);
    else EXPECT_NEAR(mean, 0.0, 0.5);
  }
  const auto moving = dir.write("moving.csv", held_csv(0.0, 60.0));
  r = zbar_cli("tare " + moving.string() + " --out " + (dir.path() / "t2.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("moving.csv:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("boom moves"), std::string::npos) << r.err;
  // The span: a known 4000 kg held like the tare; the document is /2 and carries the gain,
  // which estimate --tare uses and reports; --span without the weight is a usage error.
  const auto spanned = dir.path() / "span.json";
  r = zbar_cli("tare " + empty.string() + " --span " + loaded.string() + " --known-payload-kg 4000 --out " +
               spanned.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("boom force gain"), std::string::npos) << r.out;
  const auto sp = nlohmann::json::parse(zbar::test::read_text(spanned));
  EXPECT_EQ(sp["format"], "zbar.estimator-tare/2");
  EXPECT_NEAR(sp["boom_force_gain"].get<double>(), 1.0, 1e-3);
  EXPECT_EQ(sp["span"]["known_payload_kg"], 4000.0);
  r = zbar_cli("estimate " + loaded.string() + " --method dynamic --out " + (dir.path() / "e.csv").string() +
               " --json " + (dir.path() / "s.json").string() + " --tare " + spanned.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto ss = nlohmann::json::parse(zbar::test::read_text(dir.path() / "s.json"));
  EXPECT_NEAR(ss["scores"]["parked"]["mean_error_kg"].get<double>(), 0.0, 0.5);
  EXPECT_EQ(ss["tare"]["boom_force_gain"], sp["boom_force_gain"]);
  r = zbar_cli("tare " + empty.string() + " --span " + loaded.string() + " --out " + (dir.path() / "t3.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--known-payload-kg"), std::string::npos) << r.err;
  r = zbar_cli("tare " + empty.string() + " --span " + empty.string() + " --known-payload-kg 4000 --out " +
               (dir.path() / "t3.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("empty.csv"), std::string::npos) << r.err;
  const auto bad_gain = dir.write("bad-gain.json",
                                  "{\"format\": \"zbar.estimator-tare/2\", \"machine\": {\"geometry_hash\": \"" +
                                      sp["machine"]["geometry_hash"].get<std::string>() +
                                      "\"}, \"boom_force_offset_N\": 0, \"boom_force_gain\": 3}");
  r = zbar_cli("estimate " + loaded.string() + " --method dynamic --out " + (dir.path() / "e.csv").string() +
               " --tare " + bad_gain.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/boom_force_gain"), std::string::npos) << r.err;
  const auto bad = dir.write("bad.json", "{\"format\": \"zbar.estimator-tare/1\", \"machine\": {\"geometry_hash\": \"x\"}}");
  r = zbar_cli("estimate " + loaded.string() + " --method dynamic --out " + (dir.path() / "e.csv").string() +
               " --tare " + bad.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/boom_force_offset_N"), std::string::npos) << r.err;
}

}  // namespace

namespace {

// The weighing window on the bucket through the binary: rows inside it say "held", none
// without it or with --hold-bucket-mmps 0; --hold-after-s alone, a negative speed and
// --hold-after-s with a speed of 0 are exit 2.
TEST(EstimateCli, BucketHoldMarksTheHeldRows) {
  TempDir dir;
  const zbar::Model model = zbar::default_model();
  std::string csv = "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct\n";
  char line[256];
  for (int i = 0; i * 0.015 < 20.0; ++i) {
    const double t = i * 0.015;
    // The bucket still, then curling at 50 mm/s from 5 s to 8 s, then still again.
    const double bucket_mm = 1400.0 + 50.0 * std::clamp(t - 5.0, 0.0, 3.0);
    const auto r = zbar::test::held_row(model, 1600.0, bucket_mm, 3000.0);
    std::snprintf(line, sizeof line, "%.3f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f\n", t, r.boom_rod_kPa, r.boom_head_kPa,
                  r.boom_pos_pct, r.bucket_rod_kPa, r.bucket_head_kPa, r.bucket_pos_pct);
    csv += line;
  }
  const auto log = dir.write("bucket.csv", csv);
  const auto est = dir.path() / "est.csv";
  auto r = zbar_cli("estimate " + log.string() + " --out " + est.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(zbar::test::read_text(est).find(",held"), std::string::npos);
  r = zbar_cli("estimate " + log.string() + " --out " + est.string() + " --hold-bucket-mmps 10 --hold-after-s 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = zbar::test::read_text(est);
  int held = 0;
  for (std::size_t at = text.find(",held\n"); at != std::string::npos; at = text.find(",held\n", at + 1)) ++held;
  EXPECT_GT(held, static_cast<int>(2.5 / 0.015));
  EXPECT_LT(held, static_cast<int>(4.5 / 0.015));
  r = zbar_cli("estimate " + log.string() + " --out " + est.string() + " --hold-after-s 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-after-s"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + log.string() + " --out " + est.string() + " --hold-bucket-mmps 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(zbar::test::read_text(est).find(",held"), std::string::npos);
  r = zbar_cli("estimate " + log.string() + " --out " + est.string() + " --hold-bucket-mmps 0 --hold-after-s 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-after-s"), std::string::npos) << r.err;
  r = zbar_cli("estimate " + log.string() + " --out " + est.string() + " --hold-bucket-mmps -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hold-bucket-mmps"), std::string::npos) << r.err;
}

}  // namespace
