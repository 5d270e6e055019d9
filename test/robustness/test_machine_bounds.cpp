// A finite but absurd machine is refused when the file is read, naming the field and line.
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/run_command.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/validation.hpp"

namespace zbar {
namespace {

std::string reference_text() { return test::read_text(std::string(ZBAR_EXAMPLES_DIR) + "/machines/zbar-15t.toml"); }

std::string with_line(const std::string& text, const std::string& key, const std::string& line) {
  const std::regex re("(^|\\n)" + key + "[^\\n]*");
  return std::regex_replace(text, re, "$1" + line, std::regex_constants::format_first_only);
}

int line_of(const std::string& text, const std::string& starts_with) {
  std::istringstream is(text);
  std::string l;
  for (int n = 1; std::getline(is, l); ++n)
    if (l.rfind(starts_with, 0) == 0) return n;
  return -1;
}

void expect_refused(const std::string& key, const std::string& line, const std::string& field) {
  const std::string text = with_line(reference_text(), key, line);
  ASSERT_NE(text, reference_text()) << key;
  try {
    parse_model(text, "m.toml");
    ADD_FAILURE() << "accepted " << line;
  } catch (const MachineFileError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.line(), line_of(text, line)) << e.what();
  }
}

TEST(MachineBounds, AbsurdCoordinatesAreRefusedNamingTheField) {
  // The case: accepted before, and the pose then read boom_cyl_mm=inf.
  expect_refused("D = ", "D = [1e300, -10.0]", "joints.D");
  expect_refused("F = ", "F = [2874.7, -2e5]", "joints.F");
  expect_refused("cg = \\[1350", "cg = [1350.0, 1e200]", "bodies.boom.cg");
  expect_refused("cg = \\[3550", "cg = [-1e6, 420.0]", "payload.cg");
}

TEST(MachineBounds, AbsurdSizesAreRefused) {
  expect_refused("retracted_mm = 1175", "retracted_mm = 1e300", "cylinders.boom.retracted_mm");
  expect_refused("stroke_mm = 780", "stroke_mm = 1e12", "cylinders.bucket.stroke_mm");
  expect_refused("bore_mm = 140", "bore_mm = 1e9", "cylinders.boom.bore_mm");
  expect_refused("relief_MPa = 25", "relief_MPa = 1e30", "cylinders.boom.relief_MPa");
  expect_refused("mass_kg = 1850", "mass_kg = 1e300", "bodies.boom.mass_kg");
  expect_refused("full_scale_payload_kg", "full_scale_payload_kg = 1e308", "machine.full_scale_payload_kg");
  expect_refused("radius_mm", "radius_mm = 1e6", "tolerance.radius_mm");
}

TEST(MachineBounds, AsBuiltBoresAreBoundedToo) {
  std::string text = reference_text() + "\n[bores.boom]\nD = [1e250, -10.0]\n";
  try {
    parse_model(text, "m.toml");
    ADD_FAILURE() << "accepted an absurd as-built bore";
  } catch (const MachineFileError& e) {
    EXPECT_EQ(e.field(), "bores.boom.D") << e.what();
    EXPECT_EQ(e.line(), line_of(text, "D = [1e250")) << e.what();
  }
}

TEST(MachineBounds, TheReferenceMachineAndLargeRealOnesPass) {
  EXPECT_NO_THROW(parse_model(reference_text(), "m.toml"));
  // A machine ten times the reference in every length is still a machine.
  Machine m = default_model().machine();
  for (Vec2& j : m.joints) j *= 10.0;
  for (Vec2& b : m.bores) b *= 10.0;
  for (MassProperties& b : m.bodies) b.cg *= 10.0;
  m.payload_cg *= 10.0;
  for (CylinderSpec* c : {&m.boom_cylinder, &m.bucket_cylinder}) {
    c->retracted_mm *= 10.0;
    c->stroke_mm *= 10.0;
  }
  EXPECT_FALSE(find_problem(m)) << find_problem(m)->message;
}

TEST(MachineBounds, ThePoseCommandExitsTwoNamingFileLineAndField) {
  test::TempDir dir;
  const auto file = dir.write("absurd.toml", with_line(reference_text(), "D = ", "D = [1e300, -10.0]"));
  const auto r = test::run_command(std::string(ZBAR_EXE) + " pose " + file.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("absurd.toml:" + std::to_string(line_of(test::read_text(file), "D = ")) + ": field 'joints.D'"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("inf"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace zbar
