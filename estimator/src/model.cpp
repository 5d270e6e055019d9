#include "zbar/estimator/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "zbar/kinematics/topology.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::estimator {

namespace {

constexpr std::array<std::string_view, kMethodCount> kMethodNames{
    "static", "thesis-eq1", "ann3", "hybrid-velocity", "hybrid-accel", "default", "dynamic", "dynamic-net"};
constexpr std::array<std::string_view, kFeatureCount> kFeatureNames{
    "boom_head_kPa", "boom_rod_kPa",    "boom_diff_kPa",   "bucket_head_kPa", "bucket_rod_kPa",
    "boom_cyl_mm",   "bucket_cyl_mm",   "boom_vel_mmps",   "bucket_vel_mmps", "accel_x_mps2",
    "accel_y_mps2",  "static_kg",       "eq1_kg",          "dynamic_kg",      "boom_last_dir",
    "accel_activity_mps2"};

using Json = nlohmann::ordered_json;

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

// Reads one document with the JSON pointer of every value it takes, so that every error
// names where in the file it is.
class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw ModelFileError(source_, pointer, message);
  }
  const Json& at(const Json& obj, const std::string& pointer, const char* key) const {
    if (!obj.is_object()) fail(pointer, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(pointer + "/" + key, "missing");
    return *it;
  }
  double number(const Json& v, const std::string& pointer) const {
    if (!v.is_number()) fail(pointer, "expected a number, got " + v.dump());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(pointer, "not a finite number");
    return d;
  }
  std::string string(const Json& v, const std::string& pointer) const {
    if (!v.is_string()) fail(pointer, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  bool boolean(const Json& v, const std::string& pointer) const {
    if (!v.is_boolean()) fail(pointer, "expected true or false, got " + v.dump());
    return v.get<bool>();
  }
  const Json& array(const Json& v, const std::string& pointer) const {
    if (!v.is_array()) fail(pointer, "expected an array");
    return v;
  }
  Range range(const Json& v, const std::string& pointer) const {
    Range r;
    r.min = number(at(v, pointer, "min"), pointer + "/min");
    r.max = number(at(v, pointer, "max"), pointer + "/max");
    if (!(r.max >= r.min)) fail(pointer, "max " + number_text(r.max) + " is below min " + number_text(r.min));
    return r;
  }

 private:
  const std::string& source_;
};

}  // namespace

std::string_view name(Method m) { return kMethodNames[static_cast<std::size_t>(m)]; }
std::optional<Method> method_from_name(std::string_view s) {
  for (int i = 0; i < kMethodCount; ++i)
    if (kMethodNames[static_cast<std::size_t>(i)] == s) return static_cast<Method>(i);
  return std::nullopt;
}
std::string method_list() {
  std::string s;
  for (auto n : kMethodNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}
bool has_network(Method m) { return m != Method::Static && m != Method::ThesisEq1 && m != Method::Dynamic; }
bool is_dynamic(Method m) { return m == Method::Dynamic || m == Method::DynamicNet || m == Method::Default; }

std::string_view name(Feature f) { return kFeatureNames[static_cast<std::size_t>(f)]; }
std::optional<Feature> feature_from_name(std::string_view s) {
  for (int i = 0; i < kFeatureCount; ++i)
    if (kFeatureNames[static_cast<std::size_t>(i)] == s) return static_cast<Feature>(i);
  return std::nullopt;
}
bool needs_accelerometer(Feature f) {
  return f == Feature::AccelX || f == Feature::AccelY || f == Feature::AccelActivity;
}

std::string_view name(Activation a) { return a == Activation::Tanh ? "tanh" : "linear"; }

int EstimatorModel::parameter_count() const {
  int n = 0;
  for (const Layer& l : layers) n += static_cast<int>(l.weights.size() + l.biases.size());
  return n;
}

bool EstimatorModel::IsValid(std::string* why) const {
  if (!(sample_period_s > 0.0) || !std::isfinite(sample_period_s))
    return fail(why, "sample_period_s: " + number_text(sample_period_s) + " must be positive");
  // Below a microsecond a length step over one row is an infinite velocity (and inf - inf
  // the next row); no controller samples that fast.
  if (sample_period_s < kMinSamplePeriod_s)
    return fail(why, "sample_period_s: " + number_text(sample_period_s) + " is below " +
                         number_text(kMinSamplePeriod_s) + " s; no controller samples that fast");
  const double nyquist = 0.5 / sample_period_s;
  for (auto [field, v] : {std::pair{"input_cutoff_hz", input_cutoff_hz}, {"velocity_cutoff_hz", velocity_cutoff_hz}})
    if (!(v >= 0.0 && v < nyquist))
      return fail(why, std::string(field) + ": " + number_text(v) + " must be 0 (no filter) or positive below " +
                           number_text(nyquist) + " Hz (half the sample rate)");
  if (!(input_filter_order >= 1 && input_filter_order <= 4))
    return fail(why, "input_filter_order: " + std::to_string(input_filter_order) + " must be 1 to 4 stages");
  if (!(rest_gate_mmps >= 0.0 && std::isfinite(rest_gate_mmps)))
    return fail(why, "rest_gate_mmps: " + number_text(rest_gate_mmps) + " must be 0 (no gate) or positive");
  if (rest_gate_mmps > 0.0 && !residual) return fail(why, "rest_gate_mmps: a gate needs a residual model");
  if (!(rest_gate_accel_mps2 >= 0.0 && std::isfinite(rest_gate_accel_mps2)))
    return fail(why, "rest_gate_accel_mps2: " + number_text(rest_gate_accel_mps2) + " must be 0 (none) or positive");
  if (rest_gate_accel_mps2 > 0.0 && !(rest_gate_mmps > 0.0))
    return fail(why, "rest_gate_accel_mps2: needs rest_gate_mmps (the gate it opens)");
  if (!(hold_bucket_mmps >= 0.0 && std::isfinite(hold_bucket_mmps)))
    return fail(why, "hold_bucket_mmps: " + number_text(hold_bucket_mmps) + " must be 0 (no hold) or positive");
  if (!(hold_release_kg >= 0.0 && std::isfinite(hold_release_kg)))
    return fail(why, "hold_release_kg: " + number_text(hold_release_kg) + " must be 0 (never released) or positive");
  if (!(hold_after_s >= 0.0 && hold_after_s <= 60.0))
    return fail(why, "hold_after_s: " + number_text(hold_after_s) + " must be 0 to 60 s");
  if (!(hold_persist_kg >= 0.0 && std::isfinite(hold_persist_kg)))
    return fail(why, "hold_persist_kg: " + number_text(hold_persist_kg) + " must be 0 (no release by persistence) or positive");
  if (!(hold_persist_s >= 0.0 && hold_persist_s <= 60.0))
    return fail(why, "hold_persist_s: " + number_text(hold_persist_s) + " must be 0 to 60 s");
  if (geometry_hash.size() != 16 || geometry_hash.find_first_not_of("0123456789abcdef") != std::string::npos)
    return fail(why, "machine.geometry_hash: '" + geometry_hash + "' must be 16 lower-case hex digits");
  if (features.empty()) return fail(why, "features: empty; a model needs at least one feature");
  if (input_scaling.size() != features.size())
    return fail(why, "input_scaling: " + std::to_string(input_scaling.size()) + " ranges for " +
                         std::to_string(features.size()) + " features");
  // A span beyond double (min -1e308, max 1e308) scales to 0 * inf = NaN.
  auto range_ok = [&](const Range& r, const std::string& field) {
    if (std::isfinite(r.min) && std::isfinite(r.max) && r.max >= r.min && std::isfinite(r.max - r.min)) return true;
    return fail(why, field + ": [" + number_text(r.min) + ", " + number_text(r.max) +
                         "] must be finite, max not below min, with a finite span");
  };
  for (std::size_t i = 0; i < input_scaling.size(); ++i)
    if (!range_ok(input_scaling[i], "input_scaling." + std::to_string(i))) return false;
  if (!range_ok(output_scaling, "output_scaling")) return false;
  if (!has_network(method)) {
    if (!layers.empty()) return fail(why, "layers: method " + std::string(name(method)) + " has no network");
    if (residual) return fail(why, "residual: method " + std::string(name(method)) + " has no network");
    const Feature expected = method == Method::Static      ? Feature::StaticKg
                             : method == Method::ThesisEq1 ? Feature::Eq1Kg
                                                           : Feature::DynamicKg;
    if (features.size() != 1 || features[0] != expected)
      return fail(why, "features: method " + std::string(name(method)) + " takes exactly [\"" +
                           std::string(name(expected)) + "\"]");
    return true;
  }
  if (layers.empty()) return fail(why, "layers: method " + std::string(name(method)) + " needs a network");
  // A residual network is added to its first feature, the inverse it corrects.
  if (residual && features[0] != Feature::StaticKg && features[0] != Feature::DynamicKg)
    return fail(why, "features: a residual model's first feature is its base, static_kg or dynamic_kg, not '" +
                         std::string(name(features[0])) + "'");
  Eigen::Index width = static_cast<Eigen::Index>(features.size());
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const Layer& l = layers[i];
    const std::string at = "layers/" + std::to_string(i);
    if (l.weights.cols() != width)
      return fail(why, at + "/weights: rows of " + std::to_string(l.weights.cols()) + " weights, but " +
                           std::to_string(width) + " inputs reach this layer");
    if (l.weights.rows() < 1) return fail(why, at + "/weights: no rows");
    if (l.biases.size() != l.weights.rows())
      return fail(why, at + "/biases: " + std::to_string(l.biases.size()) + " biases for " +
                           std::to_string(l.weights.rows()) + " outputs");
    if (!l.weights.allFinite() || !l.biases.allFinite()) return fail(why, at + ": a weight or bias is not finite");
    const bool last = i + 1 == layers.size();
    if (last && (l.activation != Activation::Linear || l.weights.rows() != 1))
      return fail(why, at + ": the output layer must be linear with one output");
    if (!last && l.activation != Activation::Tanh) return fail(why, at + ": hidden layers are tanh");
    width = l.weights.rows();
  }
  return true;
}

double default_input_cutoff_hz(Method m) {
  if (is_dynamic(m)) return 0.45;
  return m == Method::Default || m == Method::Static ? 0.25 : 0.0;
}
Feature residual_base(const EstimatorModel& model) {
  return !model.features.empty() && model.features[0] == Feature::DynamicKg ? Feature::DynamicKg : Feature::StaticKg;
}
int default_input_filter_order(Method m) { return is_dynamic(m) ? 3 : 1; }

EstimatorModel make_parameter_free_model(Method m, const Machine& machine, double input_cutoff_hz,
                                         double sample_period_s) {
  if (has_network(m))
    throw std::invalid_argument("method " + std::string(name(m)) + " needs a trained model (zbar train)");
  EstimatorModel model;
  model.method = m;
  model.machine_name = machine.name;
  model.geometry_hash = geometry_hash(machine);
  model.sample_period_s = sample_period_s;
  model.input_cutoff_hz = input_cutoff_hz;
  model.velocity_cutoff_hz = 0.0;
  model.input_filter_order = default_input_filter_order(m);
  model.features = {m == Method::Static      ? Feature::StaticKg
                    : m == Method::ThesisEq1 ? Feature::Eq1Kg
                                             : Feature::DynamicKg};
  model.input_scaling = {Range{-machine.full_scale_payload_kg, machine.full_scale_payload_kg}};
  model.output_scaling = Range{-machine.full_scale_payload_kg, machine.full_scale_payload_kg};
  return model;
}

ModelFileError::ModelFileError(std::string source, std::string pointer, const std::string& message)
    : std::runtime_error(pointer.empty() ? source + ": " + message  // the file as a whole (missing, not JSON)
                                         : source + ": JSON pointer '" + pointer + "': " + message),
      source_(std::move(source)),
      pointer_(std::move(pointer)) {}

EstimatorModel parse_model_json(std::string_view text, const std::string& source) {
  Json doc;
  try {
    doc = Json::parse(text.begin(), text.end());
  } catch (const Json::parse_error& e) {
    throw ModelFileError(source, "", std::string("not valid JSON: ") + e.what());
  } catch (const Json::out_of_range& e) {  // a number beyond double (1e999): refused this way, without a position
    throw ModelFileError(source, "", std::string("not valid JSON: ") + e.what());
  }
  const Reader r(source);
  EstimatorModel m;
  const std::string format = r.string(r.at(doc, "", "format"), "/format");
  if (format != kModelFormat)
    r.fail("/format", "'" + format + "' is not a model format this build reads; expected '" +
                          std::string(kModelFormat) + "'");
  const std::string method = r.string(r.at(doc, "", "method"), "/method");
  const auto mm = method_from_name(method);
  if (!mm) r.fail("/method", "unknown method '" + method + "'; expected one of " + method_list());
  m.method = *mm;
  const Json& machine = r.at(doc, "", "machine");
  m.machine_name = r.string(r.at(machine, "/machine", "name"), "/machine/name");
  m.geometry_hash = r.string(r.at(machine, "/machine", "geometry_hash"), "/machine/geometry_hash");
  m.sample_period_s = r.number(r.at(doc, "", "sample_period_s"), "/sample_period_s");
  m.input_cutoff_hz = r.number(r.at(doc, "", "input_cutoff_hz"), "/input_cutoff_hz");
  m.velocity_cutoff_hz = r.number(r.at(doc, "", "velocity_cutoff_hz"), "/velocity_cutoff_hz");
  if (const auto it = doc.find("input_filter_order"); it != doc.end()) {
    const double order = r.number(*it, "/input_filter_order");
    if (!(order >= 1 && order <= 4 && order == std::floor(order)))
      r.fail("/input_filter_order", "value " + number_text(order) + ": must be a whole number of stages, 1 to 4");
    m.input_filter_order = static_cast<int>(order);
  }
  m.residual = r.boolean(r.at(doc, "", "residual"), "/residual");
  if (const auto it = doc.find("rest_gate_mmps"); it != doc.end()) m.rest_gate_mmps = r.number(*it, "/rest_gate_mmps");
  if (const auto it = doc.find("rest_gate_accel_mps2"); it != doc.end())
    m.rest_gate_accel_mps2 = r.number(*it, "/rest_gate_accel_mps2");
  if (const auto it = doc.find("hold_bucket_mmps"); it != doc.end()) m.hold_bucket_mmps = r.number(*it, "/hold_bucket_mmps");
  if (const auto it = doc.find("hold_after_s"); it != doc.end()) m.hold_after_s = r.number(*it, "/hold_after_s");
  if (const auto it = doc.find("hold_release_kg"); it != doc.end()) m.hold_release_kg = r.number(*it, "/hold_release_kg");
  // The release by persistence is the pair: a file with one of them would read as no release at
  // all (hold_persist_rows needs both), silently, so one without the other is refused.
  const auto persist_kg = doc.find("hold_persist_kg"), persist_s = doc.find("hold_persist_s");
  if ((persist_kg == doc.end()) != (persist_s == doc.end()))
    r.fail(persist_kg == doc.end() ? "/hold_persist_kg" : "/hold_persist_s",
           std::string("missing: the release by persistence needs both hold_persist_kg and hold_persist_s "
                       "(0 for either: no release by persistence), this model has only ") +
               (persist_kg == doc.end() ? "hold_persist_s" : "hold_persist_kg"));
  if (persist_kg != doc.end()) m.hold_persist_kg = r.number(*persist_kg, "/hold_persist_kg");
  if (persist_s != doc.end()) m.hold_persist_s = r.number(*persist_s, "/hold_persist_s");
  const Json& features = r.array(r.at(doc, "", "features"), "/features");
  for (std::size_t i = 0; i < features.size(); ++i) {
    const std::string p = "/features/" + std::to_string(i);
    const std::string f = r.string(features[i], p);
    const auto ff = feature_from_name(f);
    if (!ff) {
      std::string list;
      for (auto n : kFeatureNames) list += (list.empty() ? "" : ", ") + std::string(n);
      r.fail(p, "unknown feature '" + f + "'; expected one of " + list);
    }
    m.features.push_back(*ff);
  }
  const Json& scaling = r.array(r.at(doc, "", "input_scaling"), "/input_scaling");
  for (std::size_t i = 0; i < scaling.size(); ++i) m.input_scaling.push_back(r.range(scaling[i], "/input_scaling/" + std::to_string(i)));
  m.output_scaling = r.range(r.at(doc, "", "output_scaling"), "/output_scaling");
  const Json& layers = r.array(r.at(doc, "", "layers"), "/layers");
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const std::string p = "/layers/" + std::to_string(i);
    Layer l;
    const Json& w = r.array(r.at(layers[i], p, "weights"), p + "/weights");
    const Json& b = r.array(r.at(layers[i], p, "biases"), p + "/biases");
    const Eigen::Index rows = static_cast<Eigen::Index>(w.size());
    const Eigen::Index cols = rows > 0 && w[0].is_array() ? static_cast<Eigen::Index>(w[0].size()) : 0;
    l.weights.resize(rows, cols);
    for (Eigen::Index row = 0; row < rows; ++row) {
      const std::string pr = p + "/weights/" + std::to_string(row);
      const Json& wr = r.array(w[static_cast<std::size_t>(row)], pr);
      if (static_cast<Eigen::Index>(wr.size()) != cols)
        r.fail(pr, std::to_string(wr.size()) + " weights, but row 0 has " + std::to_string(cols));
      for (Eigen::Index c = 0; c < cols; ++c)
        l.weights(row, c) = r.number(wr[static_cast<std::size_t>(c)], pr + "/" + std::to_string(c));
    }
    l.biases.resize(static_cast<Eigen::Index>(b.size()));
    for (std::size_t k = 0; k < b.size(); ++k)
      l.biases(static_cast<Eigen::Index>(k)) = r.number(b[k], p + "/biases/" + std::to_string(k));
    const std::string act = r.string(r.at(layers[i], p, "activation"), p + "/activation");
    if (act == "tanh")
      l.activation = Activation::Tanh;
    else if (act == "linear")
      l.activation = Activation::Linear;
    else
      r.fail(p + "/activation", "unknown activation '" + act + "'; expected tanh or linear");
    m.layers.push_back(std::move(l));
  }
  if (const auto t = doc.find("training"); t != doc.end()) m.training = *t;
  std::string why;
  if (!m.IsValid(&why)) {
    // IsValid names the field as a path; turn it into the pointer of that field.
    const auto colon = why.find(':');
    std::string field = why.substr(0, colon);
    for (char& c : field)
      if (c == '.') c = '/';
    r.fail("/" + field, colon == std::string::npos ? why : why.substr(colon + 2));
  }
  return m;
}

EstimatorModel read_model_json(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError(path.string(), "", "cannot open the model file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_model_json(ss.str(), path.string());
}

namespace {
// A duration of the window in rows (1 to 65535; the core counts them in 16 bits). The
// duration is at most 60 s (IsValid); the tolerance keeps T = n dt at n rows, not n + 1.
int window_rows(double seconds, double sample_period_s) {
  const double rows = std::ceil(seconds / sample_period_s - 1e-9);
  return std::max(1, static_cast<int>(std::min(rows, 65535.0)));
}
}  // namespace

int hold_window_rows(const EstimatorModel& m) { return window_rows(m.hold_after_s, m.sample_period_s); }

int hold_persist_rows(const EstimatorModel& m) {
  if (!(m.hold_persist_kg > 0.0 && m.hold_persist_s > 0.0)) return 0;
  return window_rows(m.hold_persist_s, m.sample_period_s);
}

nlohmann::ordered_json to_json(const EstimatorModel& m) {
  Json j;
  j["format"] = kModelFormat;
  j["method"] = name(m.method);
  j["machine"] = {{"name", m.machine_name}, {"geometry_hash", m.geometry_hash}};
  j["sample_period_s"] = m.sample_period_s;
  j["input_cutoff_hz"] = m.input_cutoff_hz;
  j["velocity_cutoff_hz"] = m.velocity_cutoff_hz;
  if (m.input_filter_order != 1) j["input_filter_order"] = m.input_filter_order;  // optional, default 1
  j["residual"] = m.residual;
  if (m.rest_gate_mmps != 0.0) j["rest_gate_mmps"] = m.rest_gate_mmps;  // optional, default 0
  if (m.rest_gate_accel_mps2 != 0.0) j["rest_gate_accel_mps2"] = m.rest_gate_accel_mps2;
  if (m.hold_bucket_mmps != 0.0) {  // optional, default none
    j["hold_bucket_mmps"] = m.hold_bucket_mmps;
    j["hold_after_s"] = m.hold_after_s;
    j["hold_release_kg"] = m.hold_release_kg;
    if (m.hold_persist_kg != 0.0 || m.hold_persist_s != 0.0) {  // optional, default none
      j["hold_persist_kg"] = m.hold_persist_kg;
      j["hold_persist_s"] = m.hold_persist_s;
    }
  }
  j["features"] = Json::array();
  for (Feature f : m.features) j["features"].push_back(name(f));
  j["input_scaling"] = Json::array();
  for (const Range& r : m.input_scaling) j["input_scaling"].push_back({{"min", r.min}, {"max", r.max}});
  j["output_scaling"] = {{"min", m.output_scaling.min}, {"max", m.output_scaling.max}};
  j["layers"] = Json::array();
  for (const Layer& l : m.layers) {
    Json w = Json::array();
    for (Eigen::Index r = 0; r < l.weights.rows(); ++r) {
      Json row = Json::array();
      for (Eigen::Index c = 0; c < l.weights.cols(); ++c) row.push_back(l.weights(r, c));
      w.push_back(std::move(row));
    }
    Json b = Json::array();
    for (Eigen::Index k = 0; k < l.biases.size(); ++k) b.push_back(l.biases(k));
    j["layers"].push_back({{"weights", std::move(w)}, {"biases", std::move(b)}, {"activation", name(l.activation)}});
  }
  j["training"] = m.training;
  return j;
}

std::string to_json_text(const EstimatorModel& model) { return reports::to_json_text(to_json(model), 2); }

std::string geometry_hash(const Machine& machine) {
  // Canonical text, then FNV-1a: %.17g round-trips every double, so two files that read to
  // the same design hash alike whatever their formatting.
  std::string canon = "zbar.geometry/1";
  auto add = [&](double v) {
    canon += ' ';
    canon += number_text(v == 0.0 ? 0.0 : v);  // -0 and 0 are the same design
  };
  add(machine.full_scale_payload_kg);
  for (const Vec2& j : machine.joints) add(j.x()), add(j.y());
  for (int b = 1; b < kBodyCount; ++b) {
    const MassProperties& p = machine.bodies[static_cast<std::size_t>(b)];
    add(p.mass_kg), add(p.cg.x()), add(p.cg.y());
  }
  add(machine.payload_cg.x()), add(machine.payload_cg.y());
  for (const CylinderSpec* c : {&machine.boom_cylinder, &machine.bucket_cylinder}) {
    add(c->count), add(c->bore_mm), add(c->rod_mm), add(c->retracted_mm), add(c->stroke_mm), add(c->relief_MPa);
  }
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char ch : canon) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void require_same_design(const EstimatorModel& model, const Machine& machine, const std::string& model_source) {
  const std::string h = geometry_hash(machine);
  if (h != model.geometry_hash)
    throw ModelFileError(model_source, "/machine/geometry_hash",
                         "the model was made for machine '" + model.machine_name + "' (design " + model.geometry_hash +
                             "), not for '" + machine.name + "' (design " + h +
                             "); a model serves only machines of the design it was trained on");
}

}  // namespace zbar::estimator
