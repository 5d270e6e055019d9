#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/validation.hpp"

namespace zbar {
namespace {

std::string reference_text() {
  std::ifstream in(std::string(ZBAR_EXAMPLES_DIR) + "/machines/zbar-15t.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Replace the first line that starts with `key` (after trimming) by `line`.
std::string with_line(std::string text, const std::string& key, const std::string& line) {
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

void expect_error(const std::string& text, int line, const std::string& field, const std::string& fragment) {
  try {
    parse_model(text, "m.toml");
    FAIL() << "accepted a bad file; expected an error at field " << field;
  } catch (const MachineFileError& e) {
    EXPECT_EQ(e.source(), "m.toml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("m.toml:", 0), 0u) << e.what();
  }
}

TEST(MachineFile, EmbeddedDefaultIsTheExampleFile) {
  EXPECT_EQ(std::string(default_machine_text()), reference_text());
  const Model m = default_model();
  EXPECT_EQ(m.machine().name, "zbar-15t");
  EXPECT_DOUBLE_EQ(m.machine().full_scale_payload_kg, 6750.0);
  EXPECT_DOUBLE_EQ(m.machine().joints[index(Joint::F)].x(), 2874.7);
  EXPECT_EQ(m.boom_cylinder().count, 2);
  EXPECT_DOUBLE_EQ(m.bucket_cylinder().bore_mm, 180.0);
  EXPECT_EQ(m.machine().tolerance.model, ToleranceModel::Bore);
  EXPECT_DOUBLE_EQ(m.machine().tolerance.containment, 0.95);
}

TEST(MachineFile, AsBuiltBoresAndOverridesAreRead) {
  std::string t = reference_text();
  t += "\n[bores.boom]\nF = [2874.9, 0.1]\n\n[tolerance.overrides]\nF = 0.3\n";
  // [tolerance.overrides] after other tables is still the tolerance table's child in TOML.
  const Model m = parse_model(t, "m.toml");
  EXPECT_DOUBLE_EQ(m.bores()[index(Bore::BoomF)].x(), 2874.9);
  EXPECT_DOUBLE_EQ(m.bores()[index(Bore::BucketF)].x(), 2874.7);  // the bucket's own F bore is nominal
  EXPECT_TRUE(m.machine().bore_is_as_built[index(Bore::BoomF)]);
  EXPECT_DOUBLE_EQ(m.machine().tolerance.radius_of(Joint::F), 0.3);
  EXPECT_DOUBLE_EQ(m.machine().tolerance.radius_of(Joint::A), 0.2);
}

TEST(MachineFile, WrittenFileReadsBackToTheSameMachine) {
  std::string t = reference_text() + "\n[bores.bucket]\nI = [2725.05, 559.9]\n";
  const Model a = parse_model(t, "a.toml");
  const Model b = parse_model(to_toml(a.machine()), "b.toml");
  for (int i = 0; i < kBoreCount; ++i) EXPECT_EQ(a.bores()[i], b.bores()[i]) << i;
  for (int j = 0; j < kJointCount; ++j) EXPECT_EQ(a.machine().joints[j], b.machine().joints[j]);
  EXPECT_EQ(b.machine().name, "zbar-15t");
  EXPECT_EQ(a.machine().boom_cylinder.stroke_mm, b.machine().boom_cylinder.stroke_mm);
  EXPECT_EQ(a.machine().bodies[index(Body::Bucket)].cg, b.machine().bodies[index(Body::Bucket)].cg);
  EXPECT_TRUE(b.machine().bore_is_as_built[index(Bore::BucketI)]);
  EXPECT_FALSE(b.machine().bore_is_as_built[index(Bore::BoomA)]);
}

// Written files read like the example: its section order, numbers at the precision they
// carry, a header saying where the file came from; and still exactly the same machine.
TEST(MachineFile, WrittenFileReadsAsIfByHand) {
  Machine m = default_model().machine();
  m.bores[index(Bore::BoomD)] += Vec2(0.1 + 0.2, -1.0 / 3.0);  // values with no short decimal form
  m.bore_is_as_built[index(Bore::BoomD)] = true;
  m.bodies[index(Body::Bucket)].mass_kg = 1e-300 + 1650.0;
  m.tolerance.joint_radius_mm[index(Joint::I)] = 0.25;
  m.sensors.boom_stroke_offset_mm = 2.5;
  const std::string text = to_toml(m, "written by a test\nfrom nothing");
  EXPECT_EQ(text.rfind("# zbar machine file.", 0), 0u) << text;
  EXPECT_NE(text.find("\n# written by a test\n# from nothing\n"), std::string::npos) << text;
  EXPECT_NE(text.find("containment = 0.95\n"), std::string::npos) << text;
  EXPECT_NE(text.find("radius_mm = 0.2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("F = [2874.7, 0.0]\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("0.9499999"), std::string::npos) << text;
  // Sections in the order of examples/machines/zbar-15t.toml, bores after the joints.
  std::size_t at = 0;
  for (const char* section : {"[machine]", "[joints]", "[bores.boom]", "[tolerance]", "[tolerance.overrides]",
                              "[bodies.boom]", "[bodies.bell_crank]", "[bodies.bucket_link]", "[bodies.bucket]",
                              "[payload]", "[cylinders.boom]", "[cylinders.bucket]", "[sensors]"}) {
    const std::size_t next = text.find(std::string("\n") + section + "\n");
    ASSERT_NE(next, std::string::npos) << section << "\n" << text;
    EXPECT_GT(next, at) << section;
    at = next;
  }
  // The keys of a section in the example's order too.
  EXPECT_LT(text.find("count = 2"), text.find("bore_mm = 140.0"));
  EXPECT_LT(text.find("mass_kg = 1850.0"), text.find("cg = [1350.0, 120.0]"));
  const Machine back = parse_model(text, "back.toml").machine();
  for (int b = 0; b < kBoreCount; ++b) EXPECT_EQ(back.bores[b], m.bores[b]) << b;
  EXPECT_EQ(back.bodies[index(Body::Bucket)].mass_kg, m.bodies[index(Body::Bucket)].mass_kg);
  EXPECT_EQ(back.tolerance.containment, m.tolerance.containment);
  EXPECT_EQ(back.tolerance.joint_radius_mm[index(Joint::I)], 0.25);
  EXPECT_EQ(to_toml(back, "written by a test\nfrom nothing"), text);  // a fixed point
}

// A reference pose outside a cylinder's own stroke is refused when the file is read, naming
// the cylinder, the reference length and the stroke.
TEST(MachineFile, ReferencePoseOutsideTheStrokeIsRefused) {
  const std::string moved = with_line(reference_text(), "D = ", "D = [5000.0, -10.0]");
  expect_error(moved, line_of(moved, "[cylinders.boom]"), "cylinders.boom",
               "the reference pose puts the boom cylinder (frame:B to boom:D) at 5129.22 mm, outside its stroke 1175 "
               "to 2185 mm");
  std::string retracted = reference_text();
  retracted.replace(retracted.find("retracted_mm = 1175.0"), 21, "retracted_mm = 1800.0");
  expect_error(retracted, line_of(retracted, "[cylinders.boom]"), "cylinders.boom",
               "boom cylinder (frame:B to boom:D) at 1670.748 mm, outside its stroke 1800 to 2810 mm");
  std::string bucket = reference_text();
  bucket.replace(bucket.find("stroke_mm = 780.0"), 17, "stroke_mm = 100.0");
  expect_error(bucket, line_of(bucket, "[cylinders.bucket]"), "cylinders.bucket",
               "bucket cylinder (frame:C to bell_crank:H) at 1449.966 mm, outside its stroke 1200 to 1300 mm");
}

TEST(MachineFile, SensorOffsetsAndInertiasReadBack) {
  std::string t = reference_text();
  t = with_line(t, "mass_kg = 1850.0", "mass_kg = 1850.0\ninertia_kgm2 = 1400.0");
  t += "\n[sensors]\nboom_stroke_offset_mm = 2.5\nbucket_stroke_offset_mm = -1.5\n";
  const Model a = parse_model(t, "a.toml");
  EXPECT_DOUBLE_EQ(a.machine().sensors.boom_stroke_offset_mm, 2.5);
  EXPECT_DOUBLE_EQ(a.machine().sensors.bucket_stroke_offset_mm, -1.5);
  EXPECT_EQ(a.machine().bodies[index(Body::Boom)].inertia_kgm2, 1400.0);
  EXPECT_FALSE(a.machine().bodies[index(Body::Bucket)].inertia_kgm2.has_value());
  const Model b = parse_model(to_toml(a.machine()), "b.toml");
  EXPECT_EQ(b.machine().sensors.boom_stroke_offset_mm, 2.5);
  EXPECT_EQ(b.machine().sensors.bucket_stroke_offset_mm, -1.5);
  EXPECT_EQ(b.machine().bodies[index(Body::Boom)].inertia_kgm2, 1400.0);
  // A drawing without offsets is written without a [sensors] table.
  EXPECT_EQ(to_toml(default_model().machine()).find("[sensors]"), std::string::npos);
  // An offset as long as the stroke is a slip, not a sensor.
  const std::string bad = reference_text() + "\n[sensors]\nboom_stroke_offset_mm = 2000.0\n";
  expect_error(bad, line_of(bad, "boom_stroke_offset_mm"), "sensors.boom_stroke_offset_mm", "smaller than the stroke");
  const std::string neg = with_line(reference_text(), "mass_kg = 1850.0", "mass_kg = 1850.0\ninertia_kgm2 = -1.0");
  expect_error(neg, line_of(neg, "inertia_kgm2"), "bodies.boom.inertia_kgm2", "must be positive");
}

TEST(MachineFile, SyntaxErrorsNameTheLine) {
  const std::string t = with_line(reference_text(), "E = ", "E = [1900.0, 400.0");
  try {
    parse_model(t, "m.toml");
    FAIL();
  } catch (const MachineFileError& e) {
    EXPECT_GE(e.line(), line_of(t, "E = "));
    EXPECT_NE(std::string(e.what()).find("not valid TOML"), std::string::npos);
  }
}

TEST(MachineFile, BadFieldsNameTheirLineAndField) {
  const std::string ref = reference_text();
  {
    const std::string t = with_line(ref, "D = ", "D = [910.0]");
    expect_error(t, line_of(t, "D = "), "joints.D", "two numbers");
  }
  {
    const std::string t = with_line(ref, "radius_mm = ", "radius_mm = \"wide\"");
    expect_error(t, line_of(t, "radius_mm = "), "tolerance.radius_mm", "expected a number");
  }
  {
    const std::string t = with_line(ref, "radius_mm = ", "radius_mm = -0.2");
    expect_error(t, line_of(t, "radius_mm = "), "tolerance.radius_mm", "-0.2");
  }
  {
    const std::string t = with_line(ref, "mass_kg = 1850.0", "mass_kg = -5.0");
    expect_error(t, line_of(t, "mass_kg = -5.0"), "bodies.boom.mass_kg", "-5");
  }
  {
    const std::string t = with_line(ref, "bore_mm = 140.0", "bore_mm = 0.0");
    expect_error(t, line_of(t, "bore_mm = 0.0"), "cylinders.boom.bore_mm", "positive");
  }
  {
    const std::string t = with_line(ref, "distribution = ", "distribution = \"gaussian\"");
    expect_error(t, line_of(t, "distribution = "), "tolerance.distribution", "gaussian");
  }
  {
    const std::string t = with_line(ref, "containment = ", "containment = 1.5");
    expect_error(t, line_of(t, "containment = "), "tolerance.containment", "1.5");
  }
  {
    const std::string t = with_line(ref, "count = 2", "cout = 2");
    expect_error(t, line_of(t, "cout = 2"), "cylinders.boom.cout", "unknown key");
  }
  {
    // Coincident bores: I on top of G makes the bucket link degenerate.
    const std::string t = with_line(ref, "I = ", "I = [2120.0, -160.0]");
    expect_error(t, line_of(t, "I = "), "joints.I", "coincident");
  }
  {
    const std::string t = ref + "\n[bores.bucket_link]\nF = [1.0, 2.0]\n";
    expect_error(t, line_of(t, "F = [1.0"), "bores.bucket_link.F", "no bore");
  }
}

TEST(MachineFile, MissingPiecesAreNamed) {
  const std::string ref = reference_text();
  {
    const std::string t = with_line(ref, "H = ", "");
    expect_error(t, line_of(t, "[joints]"), "joints.H", "missing field 'H'");
  }
  {
    const std::string t = std::regex_replace(ref, std::regex("\\[payload\\]\\ncg = [^\\n]*\\n"), "");
    expect_error(t, 0, "payload", "missing table [payload]");
  }
}

TEST(MachineFile, MissingFileIsAnError) {
  EXPECT_THROW(load_model("/nonexistent/zbar.toml"), MachineFileError);
}

TEST(Model, RejectsPhysicallyImpossibleMachines) {
  Machine m = default_model().machine();
  m.bodies[index(Body::Bucket)].mass_kg = -1.0;
  try {
    Model::create(m);
    FAIL();
  } catch (const MachineInvalid& e) {
    EXPECT_EQ(e.problem().field, "bodies.bucket.mass_kg");
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos);
  }
}

}  // namespace
}  // namespace zbar
