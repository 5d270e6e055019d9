#include <string>

#include <gtest/gtest.h>

#include "zbar/calibration/measurements.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::calibration {
namespace {

const std::string kHeader = "pose,boom_cyl_mm,bucket_cyl_mm,kind,target,x_mm,y_mm,angle_deg,sigma\n";

// The line and the message of the error a text gives, or line -1 when it parses.
std::pair<int, std::string> error_of(const std::string& text) {
  try {
    parse_measurements(text, "m.csv");
  } catch (const MeasurementFileError& e) {
    return {e.line(), e.what()};
  }
  return {-1, ""};
}

TEST(Measurements, ReadsPointsAndAnglesWithTheirLines) {
  const std::string text = kHeader +
                           "p1,1500,1600,point,F,2874.1,0.5,,0.02\n"
                           "\n"
                           "p1,1500.0,1600,angle,bucket,,,12.5,0.05\n"
                           "\"p 2\",1700,1400,point,D,900,-10,,0.03\n";
  const MeasurementSet m = parse_measurements(text, "m.csv");
  ASSERT_EQ(m.poses.size(), 2u);
  ASSERT_EQ(m.observations.size(), 3u);
  EXPECT_EQ(m.poses[0].id, "p1");
  EXPECT_EQ(m.poses[1].id, "p 2");
  EXPECT_EQ(m.observations[0].kind, ObservationKind::Point);
  EXPECT_EQ(m.observations[0].joint, Joint::F);
  EXPECT_DOUBLE_EQ(m.observations[0].point_mm.x(), 2874.1);
  EXPECT_EQ(m.observations[1].kind, ObservationKind::Angle);
  EXPECT_EQ(m.observations[1].body, Body::Bucket);
  EXPECT_DOUBLE_EQ(m.observations[1].angle_deg, 12.5);
  EXPECT_EQ(m.observations[0].line, 2);
  EXPECT_EQ(m.observations[1].line, 4);  // the blank line counts
  EXPECT_EQ(m.observations[2].line, 5);
  EXPECT_EQ(m.value_count(), 5);
}

TEST(Measurements, ColumnsInAnyOrderAndCrlf) {
  const std::string text =
      "sigma,kind,target,x_mm,y_mm,angle_deg,pose,boom_cyl_mm,bucket_cyl_mm\r\n"
      "0.02,point,E,1900,400,,a,1500,1600\r\n"
      "0.05,angle,boom,,,3,a,1500,1600\r\n";
  const MeasurementSet m = parse_measurements(text, "m.csv");
  ASSERT_EQ(m.observations.size(), 2u);
  EXPECT_EQ(m.observations[1].line, 3);
  EXPECT_DOUBLE_EQ(m.poses[0].bucket_cyl_mm, 1600.0);
}

TEST(Measurements, AByteOrderMarkIsSkippedAndTheWrongFileOrSeparatorNamed) {
  const std::string rows = "a,1500,1600,point,E,1900,400,,0.02\n";
  const MeasurementSet m = parse_measurements("\xEF\xBB\xBF" + kHeader + rows, "m.csv");
  ASSERT_EQ(m.observations.size(), 1u);
  EXPECT_EQ(m.observations[0].line, 2);
  const auto [json_line, json_msg] = error_of("{\"format\": \"zbar.study/1\"}\n");
  EXPECT_EQ(json_line, 1);
  EXPECT_NE(json_msg.find("m.csv:1: a JSON document, not measurements"), std::string::npos) << json_msg;
  std::string semi = kHeader + rows;
  for (char& c : semi)
    if (c == ',') c = ';';
  const auto [semi_line, semi_msg] = error_of(semi);
  EXPECT_EQ(semi_line, 1);
  EXPECT_NE(semi_msg.find("measurements are separated by commas"), std::string::npos) << semi_msg;
}

TEST(Measurements, RoundTripsThroughCsv) {
  const std::string text = kHeader + "p1,1500.123456789,1600,point,F,2874.1,0.5,,0.02\np1,1500.123456789,1600,angle,boom,,,-3.25,0.05\n";
  const MeasurementSet a = parse_measurements(text, "m.csv");
  const MeasurementSet b = parse_measurements(to_csv(a), "again.csv");
  ASSERT_EQ(b.observations.size(), 2u);
  EXPECT_EQ(b.poses[0].boom_cyl_mm, a.poses[0].boom_cyl_mm);
  EXPECT_EQ(b.observations[0].point_mm, a.observations[0].point_mm);
  EXPECT_EQ(b.observations[1].angle_deg, a.observations[1].angle_deg);
}

TEST(Measurements, MissingColumnNamesTheHeader) {
  const auto [line, msg] = error_of("pose,boom_cyl_mm,bucket_cyl_mm,kind,target,x_mm,y_mm,sigma\n");
  EXPECT_EQ(line, 1);
  EXPECT_NE(msg.find("missing column 'angle_deg'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("m.csv:1:"), std::string::npos) << msg;
}

TEST(Measurements, UnknownOrDuplicateColumn) {
  EXPECT_NE(error_of(kHeader.substr(0, kHeader.size() - 1) + ",extra\n").second.find("unknown column 'extra'"),
            std::string::npos);
  EXPECT_NE(error_of("pose,pose,boom_cyl_mm\n").second.find("appears twice"), std::string::npos);
}

TEST(Measurements, UnknownTargetAndKind) {
  auto [line, msg] = error_of(kHeader + "p1,1500,1600,point,F,1,2,,0.02\np1,1500,1600,point,Q,1,2,,0.02\n");
  EXPECT_EQ(line, 3);
  EXPECT_NE(msg.find("unknown joint 'Q'"), std::string::npos) << msg;
  std::tie(line, msg) = error_of(kHeader + "p1,1500,1600,angle,frame,,,1,0.05\n");
  EXPECT_EQ(line, 2);
  EXPECT_NE(msg.find("unknown body 'frame'"), std::string::npos) << msg;
  std::tie(line, msg) = error_of(kHeader + "p1,1500,1600,distance,F,1,2,,0.02\n");
  EXPECT_EQ(line, 2);
  EXPECT_NE(msg.find("unknown kind 'distance'"), std::string::npos) << msg;
}

TEST(Measurements, NonPositiveSigma) {
  for (const char* sigma : {"0", "-0.02"}) {
    const auto [line, msg] = error_of(kHeader + "p1,1500,1600,point,F,1,2,," + sigma + "\n");
    EXPECT_EQ(line, 2);
    EXPECT_NE(msg.find("column 'sigma'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("must be positive"), std::string::npos) << msg;
  }
}

TEST(Measurements, RowsOfOnePoseWithDifferentReadings) {
  const auto [line, msg] =
      error_of(kHeader + "p1,1500,1600,point,F,1,2,,0.02\np2,1500,1600,point,F,1,2,,0.02\np1,1500,1601,point,E,1,2,,0.02\n");
  EXPECT_EQ(line, 4);
  EXPECT_NE(msg.find("pose 'p1'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
}

TEST(Measurements, FieldsOfTheOtherKindMustBeEmptyAndNumbersFinite) {
  EXPECT_EQ(error_of(kHeader + "p1,1500,1600,point,F,1,2,7,0.02\n").first, 2);
  EXPECT_EQ(error_of(kHeader + "p1,1500,1600,angle,boom,1,,7,0.05\n").first, 2);
  EXPECT_EQ(error_of(kHeader + "p1,1500,1600,point,F,1,,,0.02\n").first, 2);
  EXPECT_NE(error_of(kHeader + "p1,1500,1600,point,F,1,2x,,0.02\n").second.find("'2x' is not a finite number"),
            std::string::npos);
  EXPECT_EQ(error_of(kHeader + "p1,nan,1600,point,F,1,2,,0.02\n").first, 2);
  EXPECT_EQ(error_of(kHeader + "p1,1500,1600,point,F,1,2,0.02\n").first, 2);  // a field short
  EXPECT_EQ(error_of(kHeader + "p1,1500,1600,point,\"F,1,2,,0.02\n").first, 2);  // unterminated quote
}

TEST(Measurements, PoseThatDoesNotAssembleNamesItsLine) {
  const Model model = default_model();
  const MeasurementSet m =
      parse_measurements(kHeader + "ok,1670.748,1449.966,point,F,1,2,,0.02\nfar,1670.748,9000,point,F,1,2,,0.02\n", "m.csv");
  try {
    require_poses_assemble(m, model);
    FAIL() << "expected an error";
  } catch (const MeasurementFileError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("pose 'far'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not assemble"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace zbar::calibration
