// Every input the fuzzers found (test/fuzz/corpus/<reader>/regression-*) run through the
// command that reads such files: refused with exit 2 or accepted, never an internal error
// (exit 1) or a crash. The harnesses replay them too; this holds the binary to it in the
// ordinary GCC build and under ASan in .ci/run. Parameter sets go to the fixed-point core's
// own reader (Estimator::load) as the harness hands them over: the firmware has no binary
// of its own, and zbar firmware-run refuses a set whose size field disagrees with the file.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.hpp"
#include "zbar/estimator_core/estimator.hpp"
#include "zbar/simulation/scenario.hpp"

namespace zbar {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> regressions(const std::string& reader) {
  std::vector<fs::path> out;
  const fs::path dir = fs::path(ZBAR_SOURCE_DIR) / "test" / "fuzz" / "corpus" / reader;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("regression-", 0) == 0) out.push_back(e.path());
  return out;
}

void expect_clean_exit(const std::string& command, std::initializer_list<int> allowed) {
  const auto r = test::run_command(command);
  bool ok = false;
  for (int code : allowed) ok = ok || r.exit_code == code;
  EXPECT_TRUE(ok) << command << "\nexit " << r.exit_code << "\n" << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << command << "\n" << r.err;
}

TEST(FuzzRegressions, ReportJsonIsRefusedOrPlottedNeverAnInternalError) {
  test::TempDir t;
  int n = 0;
  for (const std::string reader : {"study_json", "calibration_json"})
    for (const fs::path& f : regressions(reader))
      expect_clean_exit(std::string(ZBAR_EXE) + " report " + f.string() + " --no-pdf --out " +
                            (t.path() / std::to_string(n++)).string(),
                        {0, 2});
  EXPECT_GT(n, 0);
}

// zbar compare reads saved studies too: the same inputs, as either study.
TEST(FuzzRegressions, CompareRefusesBrokenStudiesNeverAnInternalError) {
  test::TempDir t;
  const std::string good = std::string(ZBAR_SOURCE_DIR) + "/test/fuzz/corpus/study_json/seed-dlm.json";
  int n = 0;
  for (const std::string reader : {"study_json", "calibration_json"})
    for (const fs::path& f : regressions(reader)) {
      expect_clean_exit(std::string(ZBAR_EXE) + " compare " + f.string() + " " + good, {0, 2});
      expect_clean_exit(std::string(ZBAR_EXE) + " compare " + good + " " + f.string() + " --json " +
                            (t.path() / (std::to_string(n++) + ".json")).string(),
                        {0, 2});
    }
  EXPECT_GT(n, 0);
}

TEST(FuzzRegressions, MachineFilesAndMeasurementsAreRefusedOrUsed) {
  for (const fs::path& f : regressions("machine_toml"))
    expect_clean_exit(std::string(ZBAR_EXE) + " pose " + f.string(), {0, 2, 3});
  test::TempDir t;
  for (const fs::path& f : regressions("measurements_csv"))
    expect_clean_exit(std::string(ZBAR_EXE) + " calibrate " + f.string() + " --out " + (t.path() / "m.toml").string(),
                      {0, 1 /* a fit that does not converge says so */, 2});
}

// Estimator models run over a committed seed log: refused (exit 2) or estimated with a
// finite payload on every row served (EST.csv says "not-finite" where one was not).
TEST(FuzzRegressions, EstimatorModelsAreRefusedOrGiveFinitePayloads) {
  test::TempDir t;
  const std::string log = std::string(ZBAR_SOURCE_DIR) + "/test/fuzz/corpus/sensor_log/seed-loader.csv";
  int n = 0;
  for (const fs::path& f : regressions("estimator_model")) {
    const fs::path est = t.path() / ("est" + std::to_string(n++) + ".csv");
    const std::string command =
        std::string(ZBAR_EXE) + " estimate --model " + f.string() + " " + log + " --out " + est.string();
    expect_clean_exit(command, {0, 2});
    if (fs::exists(est)) EXPECT_EQ(test::read_text(est).find("not-finite"), std::string::npos) << command;
  }
  EXPECT_GT(n, 0);
}

// Sensor logs and scenarios, should the fuzzers find any: read by the commands that read them.
TEST(FuzzRegressions, SensorLogsAndScenariosAreRefusedOrRead) {
  test::TempDir t;
  for (const fs::path& f : regressions("sensor_log"))
    for (const char* skip : {"", " --skip-bad-rows"})
      expect_clean_exit(std::string(ZBAR_EXE) + " estimate " + f.string() + skip + " --out " +
                            (t.path() / "est.csv").string(),
                        {0, 2});
  // Through the reader alone: a scenario that reads may run for a long (simulated) time.
  for (const fs::path& f : regressions("scenario_toml")) {
    try {
      (void)simulation::load_scenario(f);
    } catch (const simulation::ScenarioFileError&) {
    }
  }
}

// The parameter set as fuzz_parameter_set hands it to the core: the first byte is the
// harness's switch; when odd, total_bytes is pointed at the end when it points outside,
// and a valid CRC-32 written there (so that the core's structural checks see the bytes).
struct Bytes {
  const std::uint8_t* data = nullptr;
  std::uint32_t size = 0;
  std::uint8_t byte(std::uint32_t offset) const { return offset < size ? data[offset] : std::uint8_t(0); }
};

std::vector<std::uint8_t> as_the_harness_reads(const std::string& file) {
  const std::string text = test::read_text(file);
  std::vector<std::uint8_t> set(text.begin() + 1, text.end());
  const auto n = static_cast<std::uint32_t>(set.size());
  auto put = [&](std::uint32_t at, std::uint32_t v) {
    for (std::uint32_t i = 0; i < 4; ++i) set[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  };
  if ((static_cast<unsigned char>(text[0]) & 1u) && n >= 12) {
    std::uint32_t total = 0;
    for (std::uint32_t i = 0; i < 4; ++i) total |= std::uint32_t(set[8 + i]) << (8 * i);
    if (total < 4 || total > n) {
      total = n;
      put(8, total);
    }
    put(total - 4, fxcore::crc32(Bytes{set.data(), n}, total - 4));
  }
  return set;
}

// Each set the fuzzer found is refused by the core's load (named in the file: a size no
// layout has, a neuron whose sum can leave int32), or runs its updates; under the ASan and
// UBSan build of .ci/run an overflow in them fails the test.
TEST(FuzzRegressions, ParameterSetsAreRefusedByTheCoreOrUpdateWithoutOverflow) {
  int n = 0;
  for (const fs::path& f : regressions("parameter_set")) {
    ++n;
    const std::vector<std::uint8_t> set = as_the_harness_reads(f.string());
    const Bytes mem{set.data(), static_cast<std::uint32_t>(set.size())};
    fxcore::Estimator<Bytes> e;
    const fxcore::LoadStatus s = e.load(mem);
    const std::string name = f.filename().string();
    if (name.find("size-beyond") != std::string::npos) EXPECT_EQ(s, fxcore::kLoadBadSize) << name;
    if (name.find("neuron-sum") != std::string::npos) EXPECT_EQ(s, fxcore::kLoadBadLayout) << name;
    for (std::uint16_t c : {std::uint16_t(0), std::uint16_t(2048), std::uint16_t(4095)}) {
      const std::array<std::uint16_t, 8> codes{c, c, c, c, c, c, c, c};
      const fxcore::Estimate est = e.update(codes.data());
      EXPECT_EQ((est.status & fxcore::kStatusNoParams) != 0, s != fxcore::kLoadOk) << name;
    }
  }
  EXPECT_GT(n, 0);
}

}  // namespace
}  // namespace zbar
