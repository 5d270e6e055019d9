#include "zbar/firmware/run.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "zbar/estimator_core/estimator.hpp"
#include "zbar/firmware/export.hpp"

namespace zbar::firmware {

std::vector<std::uint8_t> read_parameter_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open the parameter set");
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

fxcore::Params read_parameter_header(const std::vector<std::uint8_t>& bytes, const std::string& source) {
  const ByteSpan span{bytes.data(), bytes.size()};
  fxcore::Estimator<ByteSpan> e;
  // The size field must agree with the file before the core reads to its end.
  fxcore::Params p{};
  fxcore::FieldReader<ByteSpan> r{span, 0};
  fxcore::visit_header(r, p);
  if (bytes.size() < 12 || p.magic != fxcore::kParamsMagic)
    throw std::invalid_argument(source + ": " + fxcore::describe(fxcore::kLoadBadMagic));
  if (p.version != fxcore::kParamsVersion)
    throw std::invalid_argument(source + ": " + fxcore::describe(fxcore::kLoadBadVersion) + " " +
                                std::to_string(p.version) + ", this core reads version " +
                                std::to_string(fxcore::kParamsVersion) + " (export it again with zbar export-estimator)");
  if (p.total_bytes != bytes.size())
    throw std::invalid_argument(source + ": size field " + std::to_string(p.total_bytes) + " but the file has " +
                                std::to_string(bytes.size()) + " bytes");
  const fxcore::LoadStatus s = e.load(span);
  if (s != fxcore::kLoadOk) throw std::invalid_argument(source + ": " + fxcore::describe(s));
  return e.params();
}

std::array<double, 8> channels(const estimator::SensorRow& r) {
  return {r.boom_head_kPa, r.boom_rod_kPa, r.bucket_head_kPa, r.bucket_rod_kPa,
          r.boom_pos_pct,  r.bucket_pos_pct, r.accel_x_mps2, r.accel_y_mps2};
}

CodedLog to_codes(const fxcore::Params& params, const estimator::SensorLog& log) {
  const Transducers t = transducers_of(params);
  CodedLog c;
  c.codes.reserve(log.rows.size());
  for (const estimator::SensorRow& row : log.rows) {
    std::array<std::uint16_t, 8> codes{};
    const std::array<double, 8> v = channels(row);
    for (int j = 0; j < 8; ++j) {
      bool saturated = false;
      codes[j] = to_code(v[j], t.channel(j), saturated);
      if (saturated) ++c.saturated_rows[j];
    }
    c.codes.push_back(codes);
  }
  return c;
}

LogRun run_in_simavr(const std::string& elf, const std::vector<std::uint8_t>& params, const CodedLog& log) {
  FirmwareSimulator sim(elf, params);
  if (sim.load_status() != fxcore::kLoadOk)
    throw std::runtime_error(std::string("the firmware refused the parameter set: ") + fxcore::describe(sim.load_status()));
  LogRun r;
  r.estimates.reserve(log.codes.size());
  r.cycles.reserve(log.codes.size());
  for (const auto& codes : log.codes) {
    std::uint64_t cycles = 0;
    r.estimates.push_back(sim.update(codes, cycles));
    r.cycles.push_back(cycles);
  }
  r.resources = sim.resources();
  return r;
}

LogRun run_on_host(const std::vector<std::uint8_t>& params, const CodedLog& log) {
  const ByteSpan span{params.data(), params.size()};
  fxcore::Estimator<ByteSpan> e;
  const fxcore::LoadStatus s = e.load(span);
  if (s != fxcore::kLoadOk) throw std::runtime_error(std::string("parameter set: ") + fxcore::describe(s));
  LogRun r;
  r.estimates.reserve(log.codes.size());
  r.boom_velocity_mmps.reserve(log.codes.size());
  for (const auto& codes : log.codes) {
    r.estimates.push_back(e.update(codes.data()));
    r.boom_velocity_mmps.push_back(std::ldexp(double(e.trace().velocity[0]), -fxcore::kVelocityFrac));
  }
  return r;
}

CycleStats cycle_stats(const std::vector<std::uint64_t>& cycles) {
  CycleStats s;
  if (cycles.empty()) return s;
  std::vector<std::uint64_t> sorted = cycles;
  std::sort(sorted.begin(), sorted.end());
  s.max = sorted.back();
  double sum = 0.0;
  for (auto c : sorted) sum += double(c);
  s.mean = sum / double(sorted.size());
  const std::size_t rank = std::size_t(std::ceil(0.99 * double(sorted.size())));
  s.p99 = sorted[std::max<std::size_t>(rank, 1) - 1];
  return s;
}

std::string describe_status(std::uint16_t status) {
  if (status == 0) return "ok";
  std::string s;
  auto add = [&](const std::string& name) { s += (s.empty() ? "" : "|") + name; };
  for (int j = 0; j < 8; ++j)
    if (status & (1u << j)) add(std::string("rail:") + kChannelNames[std::size_t(j)]);
  if (status & fxcore::kStatusBoomOutsideTable) add("boom_outside_table");
  if (status & fxcore::kStatusBucketOutsideTable) add("bucket_outside_table");
  if (status & fxcore::kStatusCannotLift) add("cannot_lift");
  if (status & fxcore::kStatusSaturated) add("saturated");
  if (status & fxcore::kStatusFeatureClamped) add("feature_clamped");
  if (status & fxcore::kStatusHeld) add("held");
  if (status & fxcore::kStatusNoParams) add("no_parameters");
  return s;
}

}  // namespace zbar::firmware
