#pragma once
// Ambiguous training data (the reference study's chapter 6): input vectors that are nearly
// equal while their outputs differ, which no function can fit and which spoil a network's
// fit around them. Found with CGAL's k-d tree (Spatial_searching, fuzzy-sphere range
// queries), every input and the output scaled to [-1, 1] by its range in the data.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "zbar/estimator/log.hpp"

namespace zbar::estimator {

struct AmbiguityOptions {
  double radius = 0.02;  // inputs closer than this (Euclidean, scaled units) ...
  double jump = 0.1;     // ... whose outputs differ by more than this (scaled units)
  std::size_t max_pairs = 100000;  // pairs kept in the report (all are counted)
  bool IsValid(std::string* why) const;
};

struct AmbiguousPair {
  int line_a = 0, line_b = 0;  // file lines, line_a < line_b
  double distance = 0.0;          // scaled input distance
  double output_difference = 0.0;  // scaled |output_a - output_b|
};

struct AmbiguityReport {
  std::string source;
  std::vector<std::string> inputs;
  std::string output;
  AmbiguityOptions options;
  std::size_t rows = 0;
  std::size_t pair_count = 0;       // all pairs found
  std::size_t ambiguous_rows = 0;   // rows in at least one pair
  std::vector<AmbiguousPair> pairs;  // the first max_pairs, by line
  double ambiguous_fraction() const { return rows ? static_cast<double>(ambiguous_rows) / static_cast<double>(rows) : 0.0; }
  std::string BriefReport() const;
};

// Throws LogFileError naming a column that the table does not have.
AmbiguityReport find_ambiguity(const NumericTable& table, const std::vector<std::string>& inputs,
                               const std::string& output, const AmbiguityOptions& options = {});
nlohmann::ordered_json to_json(const AmbiguityReport& r);

}  // namespace zbar::estimator
