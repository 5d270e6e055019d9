// Sample-poses per second of the tolerance study on one thread, everything included:
// drawing, preparing each perturbed geometry, posing, rates, both cylinder forces, the lift
// capacity and all per-pose statistics (moments, histogram, regression cross moments on
// the first 20,000 samples), over the default sweep of 26 poses or at one pose.
// *Scalar: the scalar reference path (StudyOptions::vectorised = false), same results.
#include <charconv>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "zbar/kinematics/machine_file.hpp"
#include "zbar/tolerance/sampler.hpp"
#include "zbar/tolerance/study.hpp"
#include "zbar/tolerance/study_json.hpp"

namespace {

using namespace zbar;
using namespace zbar::tolerance;

std::vector<StudyPose> default_sweep(const Model& m) {
  std::vector<StudyPose> poses{{m.reference_boom_cyl_mm(), m.reference_bucket_cyl_mm()}};
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c)
      poses.push_back({m.boom_cylinder().retracted_mm + m.boom_cylinder().stroke_mm * r / 4.0,
                       m.bucket_cylinder().retracted_mm + m.bucket_cylinder().stroke_mm * c / 4.0});
  return poses;
}

void run(benchmark::State& state, Method method, ToleranceModel tm, std::int64_t regression_samples,
         bool vectorised = true, bool one_pose = false) {
  const Model model = default_model();
  const std::vector<StudyPose> poses =
      one_pose ? std::vector<StudyPose>{{model.reference_boom_cyl_mm(), model.reference_bucket_cyl_mm()}} : default_sweep(model);
  ToleranceSpec spec = model.machine().tolerance;
  spec.model = tm;
  StudyOptions o;
  o.method = method;
  o.samples = state.range(0);
  o.threads = static_cast<int>(state.range(1));
  o.plot_samples = 0;
  o.regression_samples = regression_samples;
  o.vectorised = vectorised;
  for (auto _ : state) {
    const StudyResult r = run_study(model, spec, poses, o);
    benchmark::DoNotOptimize(r.poses.data());
  }
  state.SetItemsProcessed(state.iterations() * o.samples * static_cast<std::int64_t>(poses.size()));
  state.counters["sample_poses_per_s_per_thread"] = benchmark::Counter(
      double(o.samples) * double(poses.size()) / double(o.threads), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_StudyMcBore(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Bore, 20000); }
void BM_StudyMcJoint(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Joint, 20000); }
void BM_StudyQmcBore(benchmark::State& s) { run(s, Method::Qmc, ToleranceModel::Bore, 20000); }
// Without the regression cross moments: the cost of everything else.
void BM_StudyMcBoreNoRegression(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Bore, 0); }
// The regression cross moments on every sample rather than the first 20,000.
void BM_StudyMcBoreRegressionAll(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Bore, s.range(0)); }
void BM_StudyMcBoreOnePoseRegressionAll(benchmark::State& s) {
  run(s, Method::MonteCarlo, ToleranceModel::Bore, s.range(0), true, true);
}
void BM_StudyMcBoreScalar(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Bore, 20000, false); }
void BM_StudyMcBoreNoRegressionScalar(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Bore, 0, false); }
// One pose (the reference pose): drawing the 28 deviations and preparing the geometry dominate.
void BM_StudyMcBoreOnePose(benchmark::State& s) { run(s, Method::MonteCarlo, ToleranceModel::Bore, 20000, true, true); }
BENCHMARK(BM_StudyMcBoreScalar)->Args({40000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcBoreNoRegressionScalar)->Args({40000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcBoreOnePose)->Args({400000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcBore)->Args({40000, 1})->Args({200000, 1})->Args({200000, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcJoint)->Args({40000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyQmcBore)->Args({40000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcBoreNoRegression)->Args({40000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcBoreRegressionAll)->Args({200000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StudyMcBoreOnePoseRegressionAll)->Args({400000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// One sample's 28 unit numbers and their normal deviations: the per-sample draw.
void BM_DrawBoreSample(benchmark::State& state) {
  const PhiloxSampler s(1);
  const Perturbation p = Perturbation::create(default_model().machine().tolerance, false);
  double u[kMaxDimensionCount];
  Vec2 dev[kMaxInputCount];
  std::uint64_t i = 0;
  for (auto _ : state) {
    s.fill(i++, p.dimension_count(), u);
    p.deviations(u, dev);
    benchmark::DoNotOptimize(dev);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DrawBoreSample);

// The same as the vectorised engine draws it: 16 samples' unit numbers (Philox in SIMD lanes,
// PhiloxSampler::fill16), their normal quantiles in SIMD lanes, the deviations; items are samples.
void BM_DrawBoreSampleBatch(benchmark::State& state) {
  constexpr int kLanes = 16, kStride = 32;
  const PhiloxSampler s(1);
  const Perturbation p = Perturbation::create(default_model().machine().tolerance, false);
  alignas(64) double u[kLanes][kStride], z[kLanes][kStride];
  for (auto& row : u)
    for (double& v : row) v = 0.5;
  Vec2 dev[kMaxInputCount];
  std::uint64_t i = 0;
  for (auto _ : state) {
    s.fill16(i, p.dimension_count(), u[0], kStride);
    i += kLanes;
    standard_normal_quantiles(u[0], kLanes * kStride, z[0]);
    for (int l = 0; l < kLanes; ++l) {
      p.deviations(u[l], z[l], dev);
      benchmark::DoNotOptimize(dev);
    }
  }
  state.SetItemsProcessed(state.iterations() * kLanes);
}
BENCHMARK(BM_DrawBoreSampleBatch);

// Philox alone, 16 samples of 28 unit numbers: Random123's scalar Philox4x64 sample by sample
// (PhiloxSampler::fill), and the SIMD re-statement of it (fill16); items are samples.
void BM_PhiloxSixteenScalar(benchmark::State& state) {
  const PhiloxSampler s(1);
  alignas(64) double u[16][32];
  std::uint64_t i = 0;
  for (auto _ : state) {
    for (int l = 0; l < 16; ++l) s.fill(i++, kMaxDimensionCount, u[l]);
    benchmark::DoNotOptimize(u);
  }
  state.SetItemsProcessed(state.iterations() * 16);
}
BENCHMARK(BM_PhiloxSixteenScalar);
void BM_PhiloxSixteenSimd(benchmark::State& state) {
  const PhiloxSampler s(1);
  alignas(64) double u[16][32];
  std::uint64_t i = 0;
  for (auto _ : state) {
    s.fill16(i, kMaxDimensionCount, u[0], 32);
    i += 16;
    benchmark::DoNotOptimize(u);
  }
  state.SetItemsProcessed(state.iterations() * 16);
}
BENCHMARK(BM_PhiloxSixteenSimd);

// The study JSON's text (write_json_text, what `zbar study --json` writes) of a 1,000-sample
// study over a 20x20 grid without plot samples (indented, as the command writes it), on 1 or 2
// threads; and the number conversion that is most of it: nlohmann's grisu2 (the one dump()
// uses, and so the document's bytes) against libstdc++'s std::to_chars shortest round trip,
// over every number of that document. "same_digits" is the fraction of numbers for which both
// give the same digits and exponent (where they differ, to_chars would change the bytes).
const StudyResult& grid_study() {
  static const StudyResult r = [] {
    const Model model = default_model();
    std::vector<StudyPose> poses;
    for (int a = 0; a < 20; ++a)
      for (int b = 0; b < 20; ++b)
        poses.push_back({model.boom_cylinder().retracted_mm + model.boom_cylinder().stroke_mm * (0.5 + a) / 20.0,
                         model.bucket_cylinder().retracted_mm + model.bucket_cylinder().stroke_mm * (0.5 + b) / 20.0});
    StudyOptions o;
    o.samples = 1000;
    o.plot_samples = 0;
    return run_study(model, model.machine().tolerance, poses, o);
  }();
  return r;
}

void BM_StudyJsonText(benchmark::State& state) {
  const StudyResult& r = grid_study();
  std::size_t bytes = 0;
  for (auto _ : state) {
    bytes = 0;
    write_json_text(r, 2, [&](std::string_view piece) { bytes += piece.size(); }, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(bytes);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_StudyJsonText)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

const std::vector<double>& document_numbers() {
  static const std::vector<double> v = [] {
    std::vector<double> out;
    std::function<void(const nlohmann::ordered_json&)> walk = [&](const nlohmann::ordered_json& j) {
      if (j.is_number_float()) out.push_back(j.get<double>());
      else if (j.is_structured())
        for (const auto& e : j) walk(e);
    };
    walk(to_json(grid_study()));
    return out;
  }();
  return v;
}

// Digits without leading or trailing zeros and the decimal exponent of the last one.
std::pair<std::string, int> digits_of(std::string_view text) {
  std::string digits;
  int exponent = 0, after_point = 0;
  bool point = false;
  std::size_t i = 0;
  for (; i < text.size() && text[i] != 'e' && text[i] != 'E'; ++i) {
    if (text[i] == '.') point = true;
    else if (text[i] >= '0' && text[i] <= '9') {
      digits += text[i];
      if (point) ++after_point;
    }
  }
  if (i < text.size()) exponent = std::stoi(std::string(text.substr(i + 1)));
  exponent -= after_point;
  while (!digits.empty() && digits.back() == '0') digits.pop_back(), ++exponent;
  const std::size_t lead = digits.find_first_not_of('0');
  digits = lead == std::string::npos ? std::string("0") : digits.substr(lead);
  if (digits == "0") exponent = 0;
  return {digits, exponent};
}

void number_text(benchmark::State& state, bool grisu2) {
  const std::vector<double>& v = document_numbers();
  char buf[64];
  for (auto _ : state)
    for (double x : v) {
      char* end = grisu2 ? nlohmann::detail::to_chars(buf, buf + sizeof buf, x) : std::to_chars(buf, buf + sizeof buf, x).ptr;
      benchmark::DoNotOptimize(end);
    }
  std::size_t same = 0;
  for (double x : v) {
    char* a = nlohmann::detail::to_chars(buf, buf + sizeof buf, x);
    const auto ga = digits_of(std::string_view(buf, static_cast<std::size_t>(a - buf)));
    char* b = std::to_chars(buf, buf + sizeof buf, x).ptr;
    same += ga == digits_of(std::string_view(buf, static_cast<std::size_t>(b - buf)));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(v.size()));
  state.counters["numbers"] = static_cast<double>(v.size());
  state.counters["same_digits"] = static_cast<double>(same) / static_cast<double>(v.size());
}
void BM_NumberTextGrisu2(benchmark::State& state) { number_text(state, true); }
void BM_NumberTextToChars(benchmark::State& state) { number_text(state, false); }
BENCHMARK(BM_NumberTextGrisu2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NumberTextToChars)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
