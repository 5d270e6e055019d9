#include "zbar/estimator/tare.hpp"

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
  return true;
}

Tare measure_tare(const Model& machine, const SensorLog& log, const TareOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("tare: " + why);
  if (log.size() == 0) throw std::invalid_argument(log.source + ": no rows");
  EstimatorModel model =
      make_parameter_free_model(o.method, machine.machine(), default_input_cutoff_hz(o.method), log.median_period_s());
  model.velocity_cutoff_hz = 2.0;
  const Pipeline pipeline(machine, model, log.has_accelerometer);
  const std::vector<Estimate> est = run_pipeline(pipeline, log);
  Tare t;
  t.machine_name = machine.machine().name;
  t.geometry_hash = geometry_hash(machine.machine());
  t.source = log.source;
  double sum = 0.0, sum2 = 0.0, lever = 0.0;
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
    if (first) t.from_s = time;
    first = false;
    t.to_s = time;
    sum += e.payload_force_N;
    sum2 += e.payload_force_N * e.payload_force_N;
    const Feature kg = o.method == Method::Dynamic ? Feature::DynamicKg : Feature::StaticKg;
    // payload_force_N / kg = the force one kg of payload adds here (the lever).
    if (std::abs(e.features[index(kg)]) > 1e-9) lever += e.payload_force_N / e.features[index(kg)];
    ++t.rows;
  }
  if (t.rows < 10)
    throw std::invalid_argument(log.source + ": " + std::to_string(t.rows) + " rows between " + num(o.from_s) +
                                " s and " + (o.to_s < 0 ? std::string("the end") : num(o.to_s) + " s") +
                                "; a tare needs at least 10");
  const double n = static_cast<double>(t.rows);
  t.boom_force_offset_N = sum / n;
  t.std_N = std::sqrt(std::max(0.0, sum2 / n - t.boom_force_offset_N * t.boom_force_offset_N));
  t.payload_kg_equivalent = lever != 0.0 ? t.boom_force_offset_N / (lever / n) : 0.0;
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
  if (!format.is_string() || format.get<std::string>() != kTareFormat)
    throw ModelFileError(src, "/format", "expected '" + std::string(kTareFormat) + "', got " + format.dump());
  Tare t;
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
