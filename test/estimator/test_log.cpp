#include <algorithm>

#include <gtest/gtest.h>

#include "zbar/estimator/log.hpp"

namespace zbar::estimator {
namespace {

const std::string kHeader =
    "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct,accel_x_mps2,"
    "accel_y_mps2,true_payload_kg\n";

void expect_error(const std::string& text, int line, const std::string& column, const std::string& fragment) {
  try {
    parse_log(text, "run.csv");
    FAIL() << "accepted";
  } catch (const LogFileError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), column) << e.what();
    EXPECT_NE(std::string(e.what()).find("run.csv:" + std::to_string(line) + ":"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Log, ReadsTheVirtualLoaderLayout) {
  const SensorLog log = parse_log(kHeader + "0,300,9000,10,-50,2000,50,0.1,9.8,3436\n0.015,301,9001,10.1,-51,2001,50,0,9.81,3436\n",
                                  "run.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_TRUE(log.has_accelerometer);
  EXPECT_EQ(log.rows[1].boom_head_kPa, 9001.0);
  EXPECT_EQ(log.rows[1].bucket_rod_kPa, -51.0);  // negative gauge readings are data
  EXPECT_EQ(log.lines[1], 3);
  EXPECT_EQ((*log.column("true_payload_kg"))[0], 3436.0);
  EXPECT_NEAR(log.median_period_s(), 0.015, 1e-12);
}

TEST(Log, AccelerometerColumnsAreOptional) {
  const SensorLog log = parse_log(
      "time_s,boom_rod_kPa,boom_head_kPa,boom_pos_pct,bucket_rod_kPa,bucket_head_kPa,bucket_pos_pct\n0,1,2,3,4,5,6\n",
      "run.csv");
  EXPECT_FALSE(log.has_accelerometer);
}

TEST(Log, DamageNamesLineAndColumn) {
  const std::string ok = "0,300,9000,10,-50,2000,50,0.1,9.8,3436\n";
  expect_error(kHeader + ok + "0.015,301,abc,10.1,-51,2001,50,0,9.81,3436\n", 3, "boom_head_kPa", "'abc'");
  expect_error(kHeader + ok + "0.015,301,9000,10.1,-51,2001,50,0,9.81\n", 3, "", "9 cells");
  expect_error(kHeader + ok + "0.015,301,9000,10.1,-51,2001,50,0,9.81,1,2\n", 3, "", "11 cells");
  expect_error(kHeader + ok + "0,301,9000,10.1,-51,2001,50,0,9.81,3436\n", 3, "time_s", "does not increase");
  expect_error(kHeader + ok + "0.015,301,9000,nan,-51,2001,50,0,9.81,3436\n", 3, "boom_pos_pct", "finite");
  expect_error(kHeader + ok + "0.015,301,9000,inf,-51,2001,50,0,9.81,3436\n", 3, "boom_pos_pct", "finite");
  expect_error("time_s,boom_rod_kPa\n0,1\n", 1, "boom_head_kPa", "missing from the header");
}

TEST(Log, SkipBadRowsKeepsTheCleanOnesAndListsTheRest) {
  LogReadOptions o;
  o.skip_bad_rows = true;
  const SensorLog log = parse_log(kHeader + "0,300,9000,10,-50,2000,50,0.1,9.8,3436\n" +
                                      "0.015,x,9000,10,-50,2000,50,0.1,9.8,3436\n" +
                                      "0.03,300,9000,10,-50,2000,50,0.1,9.8,3436\n" +
                                      "0.02,300,9000,10,-50,2000,50,0.1,9.8,3436\n",
                                  "run.csv", o);
  EXPECT_EQ(log.size(), 2u);
  ASSERT_EQ(log.skipped.size(), 2u);
  EXPECT_EQ(log.skipped[0].line, 3);
  EXPECT_EQ(log.skipped[0].column, "boom_rod_kPa");
  EXPECT_EQ(log.skipped[1].line, 5);
  EXPECT_EQ(log.skipped[1].column, "time_s");
}

// The reference study's printed sample (appendix E): a real machine's data with scanning
// defects. Strict reading stops at the first (line 3: two numbers in one cell); skipping
// keeps the clean rows, and time stays increasing over them.
TEST(Log, ReadsTheReferenceStudysAppendixE) {
  const std::string path = std::string(ZBAR_TEST_DATA_DIR) + "/appendix_e_sample.tsv";
  try {
    read_log(path);
    FAIL() << "the damaged sample was accepted";
  } catch (const LogFileError& e) {
    EXPECT_EQ(e.line(), 3) << e.what();
    EXPECT_EQ(e.column(), "BoomHead (kpa)") << e.what();
  }
  LogReadOptions o;
  o.skip_bad_rows = true;
  const SensorLog log = read_log(path, o);
  EXPECT_EQ(log.layout, LogLayout::ReferenceStudy);
  EXPECT_FALSE(log.has_accelerometer);
  EXPECT_EQ(log.size() + log.skipped.size(), 47u);
  EXPECT_GE(log.size(), 20u);
  EXPECT_GT(log.skipped.size(), 10u);
  for (std::size_t i = 1; i < log.size(); ++i) EXPECT_GT(log.time_s[i], log.time_s[i - 1]);
  EXPECT_EQ(log.time_s.front(), 0.015);
  EXPECT_EQ(log.rows.front().boom_rod_kPa, 307.0);
  EXPECT_EQ(log.rows.front().bucket_rod_kPa, -1630.0);
  EXPECT_EQ(log.rows.back().boom_head_kPa, 10300.0);
}

TEST(Log, AByteOrderMarkIsSkippedAndAJsonDocumentIsNamed) {
  const std::string rows = "0,300,9000,10,-50,2000,50,0.1,9.8,3436\n0.015,301,9001,10.1,-51,2001,50,0,9.81,3436\n";
  const SensorLog plain = parse_log(kHeader + rows, "run.csv");
  const SensorLog marked = parse_log("\xEF\xBB\xBF" + kHeader + rows, "run.csv");
  ASSERT_EQ(marked.size(), plain.size());
  EXPECT_EQ(marked.rows[1].boom_head_kPa, plain.rows[1].boom_head_kPa);
  EXPECT_EQ(marked.lines, plain.lines);
  // Only at the start: a mark inside the header is a column name of its own.
  expect_error("time_s,\xEF\xBB\xBF" + kHeader.substr(7) + rows, 1, "boom_rod_kPa", "missing from the header");
  expect_error("\n  {\"format\": \"zbar.study/1\"}\n", 2, "", "a JSON document, not a sensor log");
  // A machine file given where the log belongs (`zbar estimate LOG.csv MACHINE.toml`).
  expect_error("# Representative 15-t\n[machine]\nname = \"zbar-15t\"\n", 1, "", "a machine file comes before the log");
}

TEST(Log, ASemicolonSeparatedOrMiscasedHeaderSaysSo) {
  std::string semi = kHeader + "0,300,9000,10,-50,2000,50,0.1,9.8,3436\n";
  std::replace(semi.begin(), semi.end(), ',', ';');
  expect_error(semi, 1, "", "a log is separated by commas");
  std::string lower = kHeader;
  lower.replace(lower.find("boom_rod_kPa"), 12, "boom_rod_kpa");
  expect_error(lower + "0,300,9000,10,-50,2000,50,0.1,9.8,3436\n", 1, "boom_rod_kPa",
               "which has 'boom_rod_kpa': column names are case-sensitive");
}

TEST(Log, ATableForAmbiguitySkipsTheMarkAndNamesAJsonDocument) {
  const NumericTable t = parse_table("\xEF\xBB\xBF" "a,b\n1,2\n", "data.csv");
  ASSERT_EQ(t.names.size(), 2u);
  EXPECT_EQ(t.names[0], "a");
  try {
    parse_table("{}", "data.csv");
    FAIL() << "accepted";
  } catch (const LogFileError& e) {
    EXPECT_NE(std::string(e.what()).find("data.csv:1: a JSON document, not a CSV table"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace zbar::estimator
