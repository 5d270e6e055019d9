// What a first-time user trips over, through the built binary: an output given on one of the
// command's own inputs, a file of the wrong kind, a spreadsheet's byte-order mark, a README
// path run from another folder, and a summary that says where its files went.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace zbar::test {
namespace {

namespace fs = std::filesystem;

const std::string kExamples = ZBAR_EXAMPLES_DIR;

const char* kShortScenario = R"(
[scenario]
name = "short"
[start]
boom_pct = 20.0
[road]
class = "C"
[[segment]]
duration_s = 1.0
[[segment]]
duration_s = 1.5
speed_kmh = 4.0
boom_lever = 0.5
boom_target_pct = 30.0
)";

// A short virtual-loader log and the scenario it came from, in a scratch folder.
struct ScratchRun {
  TempDir dir;
  fs::path scenario, log;
  ScratchRun() {
    scenario = dir.write("short.toml", kShortScenario);
    log = dir.path() / "log.csv";
    const CommandResult r = run_zbar("simulate-run " + scenario.string() + " --payload 3000 --out " + log.string());
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  fs::path at(const std::string& name) const { return dir.path() / name; }
};

// The refusal comes before any work, names the option and the input, and leaves the input as it was.
void expect_refused_on_input(const std::string& args, const fs::path& input, const std::string& option) {
  const std::string before = read_text(input);
  const CommandResult r = run_zbar(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find("option " + option + ": " + input.string() + ": is the input file"), std::string::npos)
      << args << "\n" << r.err;
  EXPECT_EQ(read_text(input), before) << args;
}

TEST(CliNewUser, NoCommandWritesOverItsOwnInput) {
  ScratchRun run;
  const std::string log = run.log.string();
  // These replaced the log, the scenario, the model or the parameter set before.
  expect_refused_on_input("train " + log + " --out " + log, run.log, "--out");
  expect_refused_on_input("train " + log + " --out " + run.at("m.json").string() + " --json " + log, run.log, "--json");
  expect_refused_on_input("simulate-run " + run.scenario.string() + " --payload 1 --out " + run.scenario.string(),
                          run.scenario, "--out");
  expect_refused_on_input("simulate-run " + run.scenario.string() + " --payload 1 --out " + run.at("x.csv").string() +
                              " --json " + run.scenario.string(),
                          run.scenario, "--json");
  expect_refused_on_input("tare " + log + " --out " + log, run.log, "--out");
  expect_refused_on_input("ambiguity " + log + " --inputs boom_head_kPa --output true_payload_kg --json " + log,
                          run.log, "--json");

  // Refused before the model is read: any file stands for it.
  const fs::path model = run.dir.write("model.json", "{}\n"), params = run.at("params.bin");
  expect_refused_on_input("export-estimator --model " + model.string() + " --out " + model.string(), model, "--out");
  expect_refused_on_input("export-estimator --model " + model.string() + " --out " + params.string() + " --header " +
                              model.string(),
                          model, "--header");
  CommandResult r = run_zbar("export-estimator --out " + params.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_refused_on_input("firmware-run " + params.string() + " " + log + " --host --out " + params.string(), params,
                          "--out");
  expect_refused_on_input("firmware-run " + params.string() + " " + log + " --host --out " + run.at("f.csv").string() +
                              " --scores " + log,
                          run.log, "--scores");
  // The same checks as everywhere else: a missing folder is named, nothing is run.
  r = run_zbar("train " + log + " --out " + run.at("no/m.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --out: " + run.at("no/m.json").string() + ": the folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(run.at("no")));
}

TEST(CliNewUser, AFileOfTheWrongKindIsNamedAsSuch) {
  ScratchRun run;
  const fs::path study = run.at("s.json");
  CommandResult r = run_zbar("study --samples 200 --pose boom=1670.748,bucket=1449.966 --json " + study.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // A study given where a log belongs.
  for (const std::string cmd : {"estimate", "train", "tare"}) {
    r = run_zbar(cmd + " " + study.string() + " --out " + run.at("x.out").string());
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_NE(r.err.find(study.string() + ":1: a JSON document, not a sensor log"), std::string::npos) << cmd << r.err;
  }
  // The files the other way round.
  const fs::path machine = fs::path(kExamples) / "machines" / "zbar-15t.toml";
  r = run_zbar("estimate " + run.log.string() + " " + machine.string() + " --out " + run.at("x.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(the first line reads like a CSV header, not TOML)"), std::string::npos) << r.err;
  r = run_zbar("train " + run.log.string() + " " + machine.string() + " --out " + run.at("m.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(machine.string() + ":1: a TOML file (a machine or a scenario?), not a sensor log; a machine "
                       "file comes before the log"),
            std::string::npos)
      << r.err;
  r = run_zbar("firmware-run " + run.log.string() + " " + study.string() + " --out " + run.at("f.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the parameter set (zbar export-estimator --out) comes first, then the log"), std::string::npos)
      << r.err;
  r = run_zbar("simulate-run " + run.scenario.string() + " " + machine.string() + " --payload 1 --out " +
               run.at("y.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(run.scenario.string() + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(this is a scenario file, not a machine: zbar simulate-run [MACHINE.toml] SCENARIO.toml)"),
            std::string::npos)
      << r.err;
  r = run_zbar("simulate-run " + machine.string() + " --payload 1 --out " + run.at("y.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(this is a machine file, not a scenario: zbar simulate-run [MACHINE.toml] SCENARIO.toml)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(run.at("y.csv")));
  // A log given to zbar report or compare.
  r = run_zbar("report " + run.log.string() + " --out " + run.at("r").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(run.log.string() + ":1: not a JSON document (it begins 'time_s,boom_rod_kPa,"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("expected the JSON that zbar study, calibrate or estimate writes with --json"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(run.at("r") / "index.html"));
  r = run_zbar("compare " + study.string() + " " + run.log.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(run.log.string() + ":1: not a JSON document"), std::string::npos) << r.err;
  // A JSON or a log given where a machine or a scenario (TOML) belongs.
  r = run_zbar("study " + study.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(this is a JSON document, not TOML)"), std::string::npos) << r.err;
  r = run_zbar("simulate-run " + run.log.string() + " --payload 1 --out " + run.at("y.csv").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(run.log.string() + ":1: not valid TOML"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(the first line reads like a CSV header, not TOML)"), std::string::npos) << r.err;
  // A real TOML grammar error gets no such note.
  const fs::path broken = run.dir.write("broken.toml", "[machine]\nname = \n");
  r = run_zbar("study " + broken.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(broken.string() + ":2: not valid TOML"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("not TOML)"), std::string::npos) << r.err;
}

TEST(CliNewUser, ALogSavedWithAByteOrderMarkReadsAsWithout) {
  ScratchRun run;
  const fs::path bom = run.dir.write("bom.csv", "\xEF\xBB\xBF" + read_text(run.log));
  const fs::path a = run.at("a.csv"), b = run.at("b.csv");
  CommandResult r = run_zbar("estimate " + run.log.string() + " --out " + a.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_zbar("estimate " + bom.string() + " --out " + b.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_text(a), read_text(b));
}

TEST(CliNewUser, TheSummariesSayWhereTheFilesWent) {
  ScratchRun run;
  const fs::path log = run.at("l.csv"), json = run.at("l.json");
  CommandResult r = run_zbar("simulate-run " + run.scenario.string() + " --payload 0 --out " + log.string() +
                             " --json " + json.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + log.string() + " (the sensor log, CSV) and " + json.string()), std::string::npos)
      << r.out;
  const fs::path est = run.at("e.csv"), summary = run.at("e.json");
  r = run_zbar("estimate " + run.log.string() + " --out " + est.string() + " --json " + summary.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + est.string() + " (time_s,payload_kg,status)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + summary.string() + " (the summary, JSON)"), std::string::npos) << r.out;
  const fs::path tare_log = run.at("tare.csv"), tare = run.at("tare.json");
  r = run_zbar("simulate-run " + kExamples + "/runs/tare.toml --payload 0 --out " + tare_log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_zbar("tare " + tare_log.string() + " --out " + tare.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + tare.string() + " (give it to zbar estimate --tare"), std::string::npos) << r.out;
}

TEST(CliNewUser, AReadmeScenarioPathFromAnotherFolderSaysWhereTheExamplesAre) {
  TempDir dir;
  const CommandResult r = run_command("cd '" + dir.path().string() + "' && '" + ZBAR_EXE +
                                      "' simulate-run examples/runs/transport.toml --payload 3945 --out log.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("examples/runs/transport.toml: no such scenario file in " + fs::canonical(dir.path()).string()),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("the example scenarios are in the repository's examples/runs/"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "log.csv"));
}

TEST(CliNewUser, AMisspeltCommandNamesTheNearest) {
  CommandResult r = run_zbar("stdy --samples 10");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown command 'stdy' (did you mean study?)"), std::string::npos) << r.err;
  r = run_zbar("simulate --payload 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(did you mean simulate-measurements or simulate-run?)"), std::string::npos) << r.err;
  r = run_zbar("wheelbarrow");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown command 'wheelbarrow'\n"), std::string::npos) << r.err;
  // No command at all is CLI11's own message.
  r = run_zbar("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("A subcommand is required"), std::string::npos) << r.err;
}

TEST(CliNewUser, TopLevelHelpSaysTheOrderAndTheExitCodes) {
  CommandResult r = run_zbar("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("simulate-run -> tare -> train -> estimate ->"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Exit codes: 0 done, 2 bad input"), std::string::npos) << r.out;
  // Only there: a command's own help ends with its options.
  r = run_zbar("estimate --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.find("Exit codes:"), std::string::npos) << r.out;
  // --pose boom=MM alone keeps the reference bucket length: the help says so.
  r = run_zbar("study --help");
  EXPECT_NE(r.out.find("one left out is the reference pose's"), std::string::npos) << r.out;
  // The required --poses shows no default it would never use.
  r = run_zbar("simulate-measurements --help");
  EXPECT_NE(r.out.find("--poses INT REQUIRED"), std::string::npos) << r.out;
}

TEST(CliNewUser, TheControlsPathSaysWhereEveryFileWent) {
  TempDir dir;
  const fs::path log = dir.path() / "log.csv", model = dir.path() / "model.json", report = dir.path() / "train.json";
  const fs::path params = dir.path() / "params.bin", header = dir.path() / "params.h";
  const fs::path est = dir.path() / "fw.csv", scores = dir.path() / "scores.json", pairs = dir.path() / "pairs.json";
  CommandResult r = run_zbar("simulate-run " + kExamples + "/runs/transport.toml --payload 3945 --out " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_zbar("train " + log.string() + " --out " + model.string() + " --json " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote the model to " + model.string() + "\nwrote the training report to " + report.string()),
            std::string::npos)
      << r.out;
  r = run_zbar("export-estimator --model " + model.string() + " --out " + params.string() + " --header " +
               header.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + header.string() + " (the same set as a C header)"), std::string::npos) << r.out;
  r = run_zbar("firmware-run " + params.string() + " " + log.string() + " --host --out " + est.string() + " --scores " +
               scores.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + scores.string() + " (the scores, JSON)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_regular_file(scores));
  r = run_zbar("ambiguity " + log.string() + " --inputs boom_head_kPa --output true_payload_kg --json " +
               pairs.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + pairs.string() + " (every pair, JSON)"), std::string::npos) << r.out;
}

TEST(CliNewUser, TrainingOnTooShortALogSaysWhatWasLeftOut) {
  ScratchRun run;  // 2.5 s: every row within the 3 s after the start
  const CommandResult r = run_zbar("train " + run.log.string() + " --out " + run.at("m.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("training: 0 usable rows to fit (and 0 to validate), at least 10 needed; rows within 3 s of a "
                       "log's start"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(--split half)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(run.at("m.json")));
}

TEST(CliNewUser, AValueOfTheWrongTypeOrSignSaysWhatTheOptionTakes) {
  // Run by the lean zbar (study) and by zbar-full (simulate-run, train) alike.
  CommandResult r = run_zbar("study --samples 1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --samples: '1.5' is not a whole number"), std::string::npos) << r.err;
  r = run_zbar("estimate log.csv --out e.csv --hold-after-s soon");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option --hold-after-s: 'soon' is not a number"), std::string::npos) << r.err;
  // A negative seed was wrapped to 2^64 - 1 and run with.
  for (const std::string cmd : {"study --samples 10 --seed -1", "simulate-run x.toml --payload 1 --out x.csv --seed -1",
                                "train x.csv --out m.json --seed -1",
                                "simulate-measurements --poses 3 --out m.csv --perturb-seed -1"}) {
    r = run_zbar(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_NE(r.err.find("value -1: must be zero or more"), std::string::npos) << cmd << "\n" << r.err;
  }
}

}  // namespace
}  // namespace zbar::test
