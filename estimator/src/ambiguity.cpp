#include "zbar/estimator/ambiguity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <stdexcept>

#include <CGAL/Epick_d.h>
#include <CGAL/Fuzzy_sphere.h>
#include <CGAL/Kd_tree.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Search_traits_d.h>
#include <CGAL/property_map.h>

namespace zbar::estimator {

namespace {
using Kernel = CGAL::Epick_d<CGAL::Dynamic_dimension_tag>;
using Point = Kernel::Point_d;
using BaseTraits = CGAL::Search_traits_d<Kernel, CGAL::Dynamic_dimension_tag>;
using PointMap = CGAL::Pointer_property_map<Point>::type;
using Traits = CGAL::Search_traits_adapter<std::size_t, PointMap, BaseTraits>;
using Tree = CGAL::Kd_tree<Traits>;
using Sphere = CGAL::Fuzzy_sphere<Traits>;
}  // namespace

bool AmbiguityOptions::IsValid(std::string* why) const {
  if (!(radius > 0.0) || !std::isfinite(radius)) {
    if (why) *why = "--radius: " + std::to_string(radius) + " must be positive";
    return false;
  }
  if (!(jump >= 0.0) || !std::isfinite(jump)) {
    if (why) *why = "--jump: " + std::to_string(jump) + " must be zero or positive";
    return false;
  }
  return true;
}

std::string AmbiguityReport::BriefReport() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s: %zu rows, %zu ambiguous pairs (inputs within %.4g, outputs apart by more than %.4g, scaled "
                "units), %zu rows ambiguous (%.2f%%)",
                source.c_str(), rows, pair_count, options.radius, options.jump, ambiguous_rows,
                100.0 * ambiguous_fraction());
  return buf;
}

AmbiguityReport find_ambiguity(const NumericTable& table, const std::vector<std::string>& inputs,
                               const std::string& output, const AmbiguityOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("ambiguity: " + why);
  if (inputs.empty()) throw std::invalid_argument("ambiguity: --inputs names no column");
  AmbiguityReport r;
  r.source = table.source;
  r.inputs = inputs;
  r.output = output;
  r.options = options;
  const std::size_t n = table.lines.size();
  r.rows = n;
  if (n < 2) return r;
  auto scaled = [](const std::vector<double>& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    std::vector<double> s(v.size(), 0.0);
    if (*hi > *lo)
      for (std::size_t i = 0; i < v.size(); ++i) s[i] = -1.0 + 2.0 * (v[i] - *lo) / (*hi - *lo);
    return s;
  };
  std::vector<std::vector<double>> x;
  for (const std::string& c : inputs) x.push_back(scaled(table.column(c)));
  const std::vector<double> y = scaled(table.column(output));
  std::vector<Point> points;
  points.reserve(n);
  std::vector<double> coords(inputs.size());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t d = 0; d < inputs.size(); ++d) coords[d] = x[d][i];
    points.emplace_back(static_cast<int>(coords.size()), coords.begin(), coords.end());
  }
  std::vector<std::size_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = i;
  const Traits traits(CGAL::make_property_map(points));
  Tree tree(ids.begin(), ids.end(), Tree::Splitter(), traits);
  std::vector<char> ambiguous(n, 0);
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < n; ++i) {
    found.clear();
    tree.search(std::back_inserter(found), Sphere(points[i], options.radius, 0.0, traits));
    std::sort(found.begin(), found.end());
    for (std::size_t j : found) {
      if (j <= i) continue;
      const double dy = std::abs(y[i] - y[j]);
      if (!(dy > options.jump)) continue;
      double d2 = 0.0;
      for (std::size_t d = 0; d < inputs.size(); ++d) d2 += (x[d][i] - x[d][j]) * (x[d][i] - x[d][j]);
      ++r.pair_count;
      ambiguous[i] = ambiguous[j] = 1;
      if (r.pairs.size() < options.max_pairs)
        r.pairs.push_back(AmbiguousPair{table.lines[i], table.lines[j], std::sqrt(d2), dy});
    }
  }
  r.ambiguous_rows = static_cast<std::size_t>(std::count(ambiguous.begin(), ambiguous.end(), 1));
  return r;
}

nlohmann::ordered_json to_json(const AmbiguityReport& r) {
  nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
  for (const AmbiguousPair& p : r.pairs)
    pairs.push_back({{"line_a", p.line_a}, {"line_b", p.line_b}, {"distance", p.distance},
                     {"output_difference", p.output_difference}});
  return {{"source", r.source},
          {"inputs", r.inputs},
          {"output", r.output},
          {"radius", r.options.radius},
          {"jump", r.options.jump},
          {"rows", r.rows},
          {"pair_count", r.pair_count},
          {"ambiguous_rows", r.ambiguous_rows},
          {"ambiguous_fraction", r.ambiguous_fraction()},
          {"pairs", pairs}};
}

}  // namespace zbar::estimator
