// A report figure's cost by format and PNG compression: a joint's scatter figure (1,000 points,
// two ellipses, as the study report draws nine of) and a 100x100 stroke map, rendered by
// render_plot into a temporary folder. The counter "bytes" is the file's size.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "zbar/reports/figures.hpp"

namespace {

using namespace zbar::reports;
namespace fs = std::filesystem;

fs::path bench_dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("zbar-bench-reports-" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

Plot joint_figure() {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  XYPlot xy;
  xy.title = "Joint F";
  xy.x_label = "Δx (mm)";
  xy.y_label = "Δy (mm)";
  xy.equal_aspect = true;
  Points pts;
  for (int i = 0; i < 1000; ++i) {
    pts.x.push_back(0.4 * n(rng));
    pts.y.push_back(0.2 * n(rng));
  }
  pts.label = "samples";
  xy.points.push_back(pts);
  for (double k : {2.45, 3.44}) {
    Curve c;
    for (int i = 0; i <= 200; ++i) {
      const double t = 2.0 * M_PI * i / 200;
      c.x.push_back(0.4 * k * std::cos(t));
      c.y.push_back(0.2 * k * std::sin(t));
    }
    c.color = Color::Red;
    xy.curves.push_back(c);
  }
  Plot plot;
  plot.panels.emplace_back(std::move(xy));
  return plot;
}

Plot stroke_map(int cells) {
  HeatMap m;
  m.title = "Lift-capacity spread";
  m.x_label = "boom cylinder length (mm)";
  m.y_label = "bucket cylinder length (mm)";
  m.z_label = "σ (kg)";
  m.annotate = false;
  for (int i = 0; i < cells; ++i) {
    m.x.push_back(1200.0 + 10.0 * i);
    m.y.push_back(1200.0 + 8.0 * i);
  }
  for (int r = 0; r < cells; ++r) {
    m.z.emplace_back();
    for (int c = 0; c < cells; ++c) m.z.back().push_back(std::exp(-0.05 * (r + c)) + 0.01 * r);
  }
  Plot plot;
  plot.panels.emplace_back(std::move(m));
  return plot;
}

void run(benchmark::State& state, const Plot& plot, bool png, int level) {
  FigureOptions o;
  o.png = png;
  o.svg = !png;
  o.pdf = false;
  o.png_compression = level;
  const fs::path stem = bench_dir() / "figure";
  for (auto _ : state) benchmark::DoNotOptimize(render_plot(plot, stem, o));
  state.counters["bytes"] = static_cast<double>(fs::file_size(fs::path(stem.string() + (png ? ".png" : ".svg"))));
}

// Argument: FigureOptions::png_compression (-1: cairo's own level 6 and row filters).
void BM_JointFigurePng(benchmark::State& state) { run(state, joint_figure(), true, static_cast<int>(state.range(0))); }
void BM_JointFigureSvg(benchmark::State& state) { run(state, joint_figure(), false, -1); }
void BM_StrokeMapPng(benchmark::State& state) { run(state, stroke_map(static_cast<int>(state.range(0))), true, 2); }
void BM_StrokeMapSvg(benchmark::State& state) { run(state, stroke_map(static_cast<int>(state.range(0))), false, -1); }

BENCHMARK(BM_JointFigurePng)->Arg(-1)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Arg(6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_JointFigureSvg)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StrokeMapPng)->Arg(12)->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StrokeMapSvg)->Arg(12)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  fs::remove_all(bench_dir(), ec);
  return 0;
}
