#include <gtest/gtest.h>

#include <cmath>

#include "zbar/estimator/model.hpp"
#include "zbar/estimator/pipeline.hpp"
#include "zbar/kinematics/machine_file.hpp"

namespace zbar::estimator {
namespace {

EstimatorModel small_network(const Machine& m) {
  EstimatorModel em;
  em.method = Method::Default;
  em.machine_name = m.name;
  em.geometry_hash = geometry_hash(m);
  em.input_cutoff_hz = 0.8;
  em.velocity_cutoff_hz = 1.5;
  em.residual = true;
  em.features = {Feature::StaticKg, Feature::BoomVelMmps};
  em.input_scaling = {Range{-500, 7000}, Range{-200, 200}};
  em.output_scaling = Range{-300, 250};
  Layer h;
  h.weights.resize(3, 2);
  h.weights << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6;
  h.biases = Eigen::Vector3d(0.01, -0.02, 0.03);
  Layer o;
  o.weights.resize(1, 3);
  o.weights << 0.7, -0.8, 0.9;
  o.biases = Eigen::VectorXd::Constant(1, 0.05);
  o.activation = Activation::Linear;
  em.layers = {h, o};
  em.training = {{"seed", 7}};
  return em;
}

TEST(ModelFile, RoundTripsExactly) {
  const Machine m = default_model().machine();
  const EstimatorModel em = small_network(m);
  const EstimatorModel back = parse_model_json(to_json_text(em), "mem.json");
  EXPECT_EQ(to_json_text(back), to_json_text(em));
  EXPECT_EQ(back.layers[0].weights, em.layers[0].weights);
  EXPECT_EQ(back.training["seed"], 7);
}

// The dynamic methods' multi-stage filter is written (the field is optional, default 1, and
// left out of one-stage models so that their files stay as they were) and read back.
TEST(ModelFile, InputFilterOrderRoundTripsAndDefaultsToOne) {
  const Machine m = default_model().machine();
  EstimatorModel em = small_network(m);
  em.method = Method::DynamicNet;
  em.features = {Feature::DynamicKg, Feature::BoomVelMmps};
  em.input_filter_order = 3;
  const EstimatorModel back = parse_model_json(to_json_text(em), "mem.json");
  EXPECT_EQ(back.input_filter_order, 3);
  EXPECT_EQ(back.method, Method::DynamicNet);
  EXPECT_EQ(to_json_text(back), to_json_text(em));
  const EstimatorModel one = small_network(m);
  EXPECT_EQ(to_json(one).count("input_filter_order"), 0u);
  EXPECT_EQ(parse_model_json(to_json_text(one), "mem.json").input_filter_order, 1);
  const EstimatorModel dynamic = make_parameter_free_model(Method::Dynamic, m, 0.45);
  EXPECT_EQ(dynamic.features, std::vector<Feature>{Feature::DynamicKg});
  EXPECT_EQ(dynamic.input_filter_order, 3);
  std::string why;
  EXPECT_TRUE(dynamic.IsValid(&why)) << why;
}

// A residual network corrects its first feature: default (dynamic-net's design) and an older
// default on static_kg are both served by what their files say, and a residual model whose
// first feature is no inverse is refused rather than added to the wrong base.
TEST(ModelFile, AResidualModelsBaseIsItsFirstFeature) {
  const Machine m = default_model().machine();
  EstimatorModel em = small_network(m);
  EXPECT_EQ(residual_base(em), Feature::StaticKg);
  em.features = {Feature::DynamicKg, Feature::BoomVelMmps};
  EXPECT_EQ(residual_base(em), Feature::DynamicKg);
  em.features = {Feature::BoomVelMmps, Feature::StaticKg};
  std::string why;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_NE(why.find("first feature is its base"), std::string::npos) << why;
  EXPECT_NE(why.find("boom_vel_mmps"), std::string::npos) << why;
  EXPECT_EQ(default_input_filter_order(Method::Default), 3);
  EXPECT_EQ(default_input_cutoff_hz(Method::Default), 0.45);
}

void expect_error(const std::string& text, const std::string& pointer, const std::string& fragment) {
  try {
    parse_model_json(text, "m.json");
    FAIL() << "accepted: " << text;
  } catch (const ModelFileError& e) {
    EXPECT_EQ(e.pointer(), pointer) << e.what();
    const std::string where = pointer.empty() ? "m.json: " : "m.json: JSON pointer '" + pointer + "'";
    EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
    if (pointer.empty()) {
      EXPECT_EQ(std::string(e.what()).find("JSON pointer"), std::string::npos) << e.what();
    }
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(ModelFile, ErrorsNameTheFileAndPointer) {
  const Machine m = default_model().machine();
  auto j = to_json(small_network(m));
  auto with = [&](auto edit) {
    auto k = j;
    edit(k);
    return k.dump();
  };
  expect_error("{", "", "not valid JSON");
  expect_error(with([](auto& k) { k["format"] = "other/2"; }), "/format", "other/2");
  expect_error(with([](auto& k) { k["method"] = "magic"; }), "/method", "magic");
  expect_error(with([](auto& k) { k.erase("residual"); }), "/residual", "missing");
  expect_error(with([](auto& k) { k["features"][1] = "speed"; }), "/features/1", "speed");
  expect_error(with([](auto& k) { k["layers"][0]["weights"][2][1] = "x"; }), "/layers/0/weights/2/1", "number");
  expect_error(with([](auto& k) { k["layers"][1]["weights"][0].push_back(1.0); }), "/layers/1/weights",
               "3 inputs reach");
  expect_error(with([](auto& k) { k["input_scaling"][0]["max"] = -1e9; }), "/input_scaling/0", "below min");
  expect_error(with([](auto& k) { k["machine"]["geometry_hash"] = "xyz"; }), "/machine/geometry_hash", "16");
  expect_error(with([](auto& k) { k["input_cutoff_hz"] = 40.0; }), "/input_cutoff_hz", "half the sample rate");
  expect_error(with([](auto& k) { k["input_filter_order"] = 5; }), "/input_filter_order", "1 to 4");
  expect_error(with([](auto& k) { k["input_filter_order"] = 2.5; }), "/input_filter_order", "whole number");
}

// The hash follows the design, not the individual: a calibrated machine (as-built bores,
// sensor offsets, another name) keeps it; a moved joint or another mass changes it.
TEST(GeometryHash, CoversTheDesignNotTheIndividual) {
  const Machine drawing = default_model().machine();
  const std::string h = geometry_hash(drawing);
  EXPECT_EQ(h.size(), 16u);
  Machine built = drawing;
  built.name = "serial 0042";
  built.sensors.boom_stroke_offset_mm = 2.0;
  built.bores[index(Bore::BoomD)] += Vec2(0.3, -0.1);
  built.bore_is_as_built[index(Bore::BoomD)] = true;
  EXPECT_EQ(geometry_hash(built), h);
  Machine other = drawing;
  other.joints[index(Joint::F)] += Vec2(1.0, 0.0);
  EXPECT_NE(geometry_hash(other), h);
  Machine heavier = drawing;
  heavier.bodies[index(Body::Bucket)].mass_kg += 1.0;
  EXPECT_NE(geometry_hash(heavier), h);
  EXPECT_NO_THROW(require_same_design(small_network(drawing), built, "m.json"));
  EXPECT_THROW(require_same_design(small_network(drawing), other, "m.json"), ModelFileError);
}

// The network's arithmetic: one hand-computed evaluation.
TEST(Network, TanhHiddenLinearOutputScaled) {
  const Model model = default_model();
  const EstimatorModel em = small_network(model.machine());
  const Pipeline p(model, em, false);
  PipelineState s = p.make_state();
  std::array<double, kFeatureCount> f{};
  f[index(Feature::StaticKg)] = 3250.0;   // unit 0
  f[index(Feature::BoomVelMmps)] = 100.0;  // unit 0.5
  const double h0 = std::tanh(0.01 + 0.1 * 0 - 0.2 * 0.5), h1 = std::tanh(-0.02 + 0.3 * 0 + 0.4 * 0.5),
               h2 = std::tanh(0.03 - 0.5 * 0 + 0.6 * 0.5);
  const double u = 0.05 + 0.7 * h0 - 0.8 * h1 + 0.9 * h2;
  EXPECT_NEAR(p.network_output(f, s), -300.0 + 0.5 * (u + 1.0) * 550.0, 1e-12);
}

}  // namespace
}  // namespace zbar::estimator

namespace zbar::estimator {
namespace {

// The gate at rest is written only when set, read back, and refused on a model that is not
// a residual (it would gate nothing) or with a negative speed.
TEST(ModelFile, RestGateRoundTripsAndIsOptional) {
  const Machine m = default_model().machine();
  EstimatorModel em = small_network(m);
  EXPECT_EQ(to_json(em).count("rest_gate_mmps"), 0u);
  em.rest_gate_mmps = 10.0;
  const EstimatorModel back = parse_model_json(to_json_text(em), "mem.json");
  EXPECT_EQ(back.rest_gate_mmps, 10.0);
  EXPECT_EQ(to_json_text(back), to_json_text(em));
  std::string why;
  em.rest_gate_mmps = -1.0;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_NE(why.find("rest_gate_mmps"), std::string::npos) << why;
  em.rest_gate_mmps = 5.0;
  em.residual = false;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_EQ(feature_from_name("boom_last_dir"), Feature::BoomLastDir);
  EXPECT_EQ(feature_from_name("accel_activity_mps2"), Feature::AccelActivity);
  EXPECT_TRUE(needs_accelerometer(Feature::AccelActivity));
  // The accelerometer's opening of the gate: written only when set, needs the gate itself.
  EstimatorModel shaken = small_network(m);
  shaken.rest_gate_mmps = 5.0;
  shaken.rest_gate_accel_mps2 = 0.5;
  const EstimatorModel back2 = parse_model_json(to_json_text(shaken), "mem.json");
  EXPECT_EQ(back2.rest_gate_accel_mps2, 0.5);
  EXPECT_EQ(to_json_text(back2), to_json_text(shaken));
  shaken.rest_gate_mmps = 0.0;
  EXPECT_FALSE(shaken.IsValid(&why));
  EXPECT_NE(why.find("rest_gate_accel_mps2"), std::string::npos) << why;
}

// The weighing window on the bucket is written only when set, read back, and a negative
// speed or an hour-long hold is refused.
TEST(ModelFile, BucketHoldRoundTripsAndIsOptional) {
  const Machine m = default_model().machine();
  EstimatorModel em = small_network(m);
  EXPECT_EQ(to_json(em).count("hold_bucket_mmps"), 0u);
  em.hold_bucket_mmps = 10.0;
  em.hold_after_s = 1.0;
  em.hold_release_kg = 675.0;
  const EstimatorModel back = parse_model_json(to_json_text(em), "mem.json");
  EXPECT_EQ(back.hold_bucket_mmps, 10.0);
  EXPECT_EQ(back.hold_after_s, 1.0);
  EXPECT_EQ(back.hold_release_kg, 675.0);
  EXPECT_EQ(to_json_text(back), to_json_text(em));
  std::string why;
  em.hold_bucket_mmps = -1.0;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_NE(why.find("hold_bucket_mmps"), std::string::npos) << why;
  em.hold_bucket_mmps = 10.0;
  em.hold_after_s = 3600.0;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_NE(why.find("hold_after_s"), std::string::npos) << why;
}

// The window's release by persistence: written with the window only when set, read back
// (a file without it: none), its length in rows as the core counts them, bad values named.
TEST(ModelFile, HoldPersistRoundTripsAndIsOptional) {
  const Machine m = default_model().machine();
  EstimatorModel em = small_network(m);
  em.hold_bucket_mmps = 10.0;
  em.hold_after_s = 1.0;
  em.hold_release_kg = 675.0;
  EXPECT_EQ(to_json(em).count("hold_persist_kg"), 0u);
  EXPECT_EQ(hold_persist_rows(em), 0);
  em.hold_persist_kg = 270.0;
  em.hold_persist_s = 1.0;
  const EstimatorModel back = parse_model_json(to_json_text(em), "mem.json");
  EXPECT_EQ(back.hold_persist_kg, 270.0);
  EXPECT_EQ(back.hold_persist_s, 1.0);
  EXPECT_EQ(to_json_text(back), to_json_text(em));
  EXPECT_EQ(hold_persist_rows(em), static_cast<int>(std::lround(1.0 / em.sample_period_s)));
  std::string why;
  em.hold_persist_kg = -1.0;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_NE(why.find("hold_persist_kg: -1"), std::string::npos) << why;
  em.hold_persist_kg = 270.0;
  em.hold_persist_s = 61.0;
  EXPECT_FALSE(em.IsValid(&why));
  EXPECT_NE(why.find("hold_persist_s: 61"), std::string::npos) << why;
}

// One of the pair alone in a file would read as no release by persistence, without a word.
TEST(ModelFile, HoldPersistNeedsBothKeys) {
  EstimatorModel em = small_network(default_model().machine());
  em.hold_bucket_mmps = 10.0;
  em.hold_after_s = 1.0;
  em.hold_persist_kg = 270.0;
  em.hold_persist_s = 1.25;
  const std::string text = to_json_text(em);
  const auto without = [&](const std::string& key) {
    const auto at = text.find("\"" + key + "\"");
    const auto end = text.find_first_of(",}", at);
    EXPECT_NE(at, std::string::npos) << key;
    return text.substr(0, at) + text.substr(end + 1);
  };
  expect_error(without("hold_persist_s"), "/hold_persist_s", "this model has only hold_persist_kg");
  expect_error(without("hold_persist_kg"), "/hold_persist_kg", "this model has only hold_persist_s");
}

}  // namespace
}  // namespace zbar::estimator
