#include "zbar/estimator/tare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "zbar/estimator/evaluate.hpp"
#include "zbar/estimator/pipeline.hpp"

namespace zbar::estimator {

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

bool TareOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!std::isfinite(from_s) || !std::isfinite(to_s)) return bad("from_s and to_s must be finite");
  if (to_s >= 0.0 && !(to_s > from_s)) return bad("to_s " + num(to_s) + " must lie after from_s " + num(from_s));
  if (method != Method::Static && method != Method::Dynamic)
    return bad("method " + std::string(name(method)) + ": a tare averages with static or dynamic");
  if (!(max_boom_speed_mmps > 0.0)) return bad("max_boom_speed_mmps must be positive");
  if (!(max_accel_std_mps2 > 0.0)) return bad("max_accel_std_mps2 must be positive");
  return true;
}

namespace {

// Means over one hold of what the span needs apart: the boom force as read (before any tare),
// the linkage's share of it, the force per kg of payload (the lever) and the payload force.
struct Hold {
  double raw_force_N = 0.0, linkage_N = 0.0, per_kg_N = 0.0, payload_force_N = 0.0, std_N = 0.0;
  double from_s = 0.0, to_s = 0.0;
  std::size_t rows = 0, lever_rows = 0;
};

Hold measure_hold(const Model& machine, const SensorLog& log, const TareOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("tare: " + why);
  if (log.size() == 0) throw std::invalid_argument(log.source + ": no rows");
  EstimatorModel model =
      make_parameter_free_model(o.method, machine.machine(), default_input_cutoff_hz(o.method), log.median_period_s());
  model.velocity_cutoff_hz = 2.0;
  const Pipeline pipeline(machine, model, log.has_accelerometer);
  const std::vector<Estimate> est = run_pipeline(pipeline, log);
  const CylinderSpec& boom = machine.boom_cylinder();
  Hold h;
  double sum2 = 0.0;
  // The accelerometer's two axes over the hold (sums of x and x^2): a machine that drives or
  // rocks is not parked, and what its boom force carries is not the transducers' offsets.
  double ax = 0.0, ax2 = 0.0, ay = 0.0, ay2 = 0.0;
  bool first = true;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const double time = log.time_s[i];
    if (time < o.from_s || (o.to_s >= 0.0 && time > o.to_s)) continue;
    const Estimate& e = est[i];
    if (e.status != EstimateStatus::Ok)
      throw std::invalid_argument(log.source + ":" + std::to_string(log.lines[i]) + ": the hold's row is not served (" +
                                  status_code(e.status) + "); a tare needs a held, weighable pose");
    const double v = e.features[index(Feature::BoomVelMmps)];
    if (std::abs(v) > o.max_boom_speed_mmps)
      throw std::invalid_argument(log.source + ":" + std::to_string(log.lines[i]) + ": the boom moves at " + num(v) +
                                  " mm/s during the hold (at most " + num(o.max_boom_speed_mmps) +
                                  "); a tare needs the boom held");
    if (first) h.from_s = time;
    first = false;
    h.to_s = time;
    ax += log.rows[i].accel_x_mps2;
    ax2 += log.rows[i].accel_x_mps2 * log.rows[i].accel_x_mps2;
    ay += log.rows[i].accel_y_mps2;
    ay2 += log.rows[i].accel_y_mps2 * log.rows[i].accel_y_mps2;
    // Step 4's boom force without a tare (the pipeline ran with none).
    const double raw = boom.count * (e.features[index(Feature::BoomHeadKPa)] / 1000.0 * boom.head_area_mm2() -
                                     e.features[index(Feature::BoomRodKPa)] / 1000.0 * boom.rod_side_area_mm2());
    h.raw_force_N += raw;
    h.linkage_N += raw - e.payload_force_N;
    h.payload_force_N += e.payload_force_N;
    sum2 += e.payload_force_N * e.payload_force_N;
    const Feature kg = o.method == Method::Dynamic ? Feature::DynamicKg : Feature::StaticKg;
    // payload_force_N / kg = the force one kg of payload adds here (the lever).
    if (std::abs(e.features[index(kg)]) > 1e-9) {
      h.per_kg_N += e.payload_force_N / e.features[index(kg)];
      ++h.lever_rows;
    }
    ++h.rows;
  }
  if (h.rows < 10)
    throw std::invalid_argument(log.source + ": " + std::to_string(h.rows) + " rows between " + num(o.from_s) +
                                " s and " + (o.to_s < 0 ? std::string("the end") : num(o.to_s) + " s") +
                                "; a tare needs at least 10");
  const double n = static_cast<double>(h.rows);
  if (log.has_accelerometer) {
    const double sx = std::sqrt(std::max(0.0, ax2 / n - (ax / n) * (ax / n)));
    const double sy = std::sqrt(std::max(0.0, ay2 / n - (ay / n) * (ay / n)));
    if (sx > o.max_accel_std_mps2 || sy > o.max_accel_std_mps2)
      throw std::invalid_argument(log.source + ": the accelerometer varies by " + num(sx) + " m/s^2 (accel_x_mps2) and " +
                                  num(sy) + " m/s^2 (accel_y_mps2) between " + num(h.from_s) + " s and " +
                                  num(h.to_s) + " s (standard deviation, at most " + num(o.max_accel_std_mps2) +
                                  "); a tare needs the machine parked");
  }
  h.raw_force_N /= n;
  h.linkage_N /= n;
  h.payload_force_N /= n;
  h.std_N = std::sqrt(std::max(0.0, sum2 / n - h.payload_force_N * h.payload_force_N));
  if (h.lever_rows > 0) h.per_kg_N /= static_cast<double>(h.lever_rows);
  return h;
}

}  // namespace

Tare measure_tare(const Model& machine, const SensorLog& log, const TareOptions& o) {
  const Hold h = measure_hold(machine, log, o);
  Tare t;
  t.machine_name = machine.machine().name;
  t.geometry_hash = geometry_hash(machine.machine());
  t.source = log.source;
  t.from_s = h.from_s;
  t.to_s = h.to_s;
  t.rows = h.rows;
  t.boom_force_offset_N = h.payload_force_N;
  t.std_N = h.std_N;
  t.payload_kg_equivalent = h.per_kg_N != 0.0 ? t.boom_force_offset_N / h.per_kg_N : 0.0;
  return t;
}

Tare measure_span(const Model& machine, const SensorLog& empty, const TareOptions& empty_hold,
                  const SensorLog& loaded, const TareOptions& loaded_hold, double known_payload_kg) {
  if (!(known_payload_kg > 0.0) || !std::isfinite(known_payload_kg))
    throw std::invalid_argument("span: the known payload " + num(known_payload_kg) + " kg must be a positive weight");
  Tare t = measure_tare(machine, empty, empty_hold);
  const Hold e = measure_hold(machine, empty, empty_hold);
  const Hold l = measure_hold(machine, loaded, loaded_hold);
  if (l.lever_rows == 0)
    throw std::invalid_argument(loaded.source + ": the loaded hold's pose has no lever for the payload");
  // read = gain * (linkage + kg * per_kg) + offset, on both holds (the empty one with kg = 0).
  const double true_rise = l.linkage_N + known_payload_kg * l.per_kg_N - e.linkage_N;
  if (!(true_rise > 0.0))
    throw std::invalid_argument(loaded.source + ": the known weight does not raise the boom force the machine file "
                                "predicts above the empty hold's; a span needs the weight in the bucket");
  const double gain = (l.raw_force_N - e.raw_force_N) / true_rise;
  if (!(gain >= 0.8 && gain <= 1.25))
    throw std::invalid_argument(loaded.source + ": the boom force rose " + num(l.raw_force_N - e.raw_force_N) +
                                " N from the empty hold, " + num(gain) + " times what " + num(known_payload_kg) +
                                " kg should add; a transducer's gain error is within [0.8, 1.25]: check the "
                                "weight and that this is the loaded hold");
  t.has_span = true;
  t.boom_force_gain = gain;
  t.boom_force_offset_N = e.raw_force_N - gain * e.linkage_N;
  t.span_source = loaded.source;
  t.known_payload_kg = known_payload_kg;
  t.span_from_s = l.from_s;
  t.span_to_s = l.to_s;
  t.span_rows = l.rows;
  t.span_std_N = l.std_N;
  // What the tare alone made of the weight: (read - tare - linkage) / per_kg.
  t.span_payload_kg_before = (l.payload_force_N - e.payload_force_N) / l.per_kg_N;
  return t;
}

nlohmann::ordered_json to_json(const Tare& t) {
  return {{"format", kTareFormat},
          {"machine", {{"name", t.machine_name}, {"geometry_hash", t.geometry_hash}}},
          {"log", t.source},
          {"from_s", t.from_s},
          {"to_s", t.to_s},
          {"rows", t.rows},
          {"boom_force_offset_N", t.boom_force_offset_N},
          {"std_N", t.std_N},
          {"payload_kg_equivalent", t.payload_kg_equivalent}};
}

nlohmann::ordered_json to_json_document(const Tare& t) {
  nlohmann::ordered_json j = to_json(t);
  if (!t.has_span) return j;
  j["format"] = kSpanTareFormat;
  j["boom_force_gain"] = t.boom_force_gain;
  j["span"] = {{"log", t.span_source},
               {"known_payload_kg", t.known_payload_kg},
               {"from_s", t.span_from_s},
               {"to_s", t.span_to_s},
               {"rows", t.span_rows},
               {"std_N", t.span_std_N},
               {"payload_kg_with_the_tare_alone", t.span_payload_kg_before}};
  return j;
}

Tare read_tare_json(const std::filesystem::path& path) {
  const std::string src = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError(src, "", "cannot open the tare file");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw ModelFileError(src, "", std::string("not valid JSON: ") + e.what());
  }
  auto need = [&](const nlohmann::json& obj, const std::string& pointer, const char* key) -> const nlohmann::json& {
    if (!obj.is_object()) throw ModelFileError(src, pointer, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) throw ModelFileError(src, pointer + "/" + key, "missing");
    return *it;
  };
  const nlohmann::json& format = need(doc, "", "format");
  const bool span = format.is_string() && format.get<std::string>() == kSpanTareFormat;
  if (!span && (!format.is_string() || format.get<std::string>() != kTareFormat))
    throw ModelFileError(src, "/format",
                         "expected '" + std::string(kTareFormat) + "' or '" + std::string(kSpanTareFormat) + "', got " +
                             format.dump());
  Tare t;
  if (span) {
    const nlohmann::json& gain = need(doc, "", "boom_force_gain");
    if (!gain.is_number() || !(gain.get<double>() >= 0.8 && gain.get<double>() <= 1.25))
      throw ModelFileError(src, "/boom_force_gain", "expected a number in [0.8, 1.25], got " + gain.dump());
    t.has_span = true;
    t.boom_force_gain = gain.get<double>();
  }
  const nlohmann::json& m = need(doc, "", "machine");
  const nlohmann::json& hash = need(m, "/machine", "geometry_hash");
  if (!hash.is_string()) throw ModelFileError(src, "/machine/geometry_hash", "expected a string, got " + hash.dump());
  t.geometry_hash = hash.get<std::string>();
  if (const auto it = m.find("name"); it != m.end() && it->is_string()) t.machine_name = it->get<std::string>();
  const nlohmann::json& offset = need(doc, "", "boom_force_offset_N");
  if (!offset.is_number() || !std::isfinite(offset.get<double>()))
    throw ModelFileError(src, "/boom_force_offset_N", "expected a finite number, got " + offset.dump());
  t.boom_force_offset_N = offset.get<double>();
  t.source = src;
  return t;
}

void require_same_design(const Tare& tare, const Machine& machine, const std::string& source) {
  const std::string h = geometry_hash(machine);
  if (h != tare.geometry_hash)
    throw ModelFileError(source, "/machine/geometry_hash",
                         "the tare was measured on a machine of design " + tare.geometry_hash + ", not on '" +
                             machine.name + "' (design " + h + ")");
}

}  // namespace zbar::estimator
