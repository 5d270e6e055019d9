#pragma once
// What the study and calibration report builders share: a JSON reader whose every complaint
// names the source and the JSON pointer, and the fixed number formats that make a re-plot
// reproduce the tables byte for byte. Private to zbar::reports.

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "zbar/kinematics/number_text.hpp"

namespace zbar::reports::detail {

using json = nlohmann::ordered_json;

// A position in a report's input JSON that knows where it is, so every complaint names the
// file and the JSON pointer. Error is the exception type thrown (its what() is
// "SOURCE: POINTER: what").
template <class Error>
class JsonNode {
 public:
  JsonNode(const json& j, std::string pointer, const std::string& source) : j_(&j), pointer_(std::move(pointer)), source_(&source) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(*source_ + ": " + (pointer_.empty() ? "/" : pointer_) + ": " + what);
  }
  const std::string& pointer() const { return pointer_; }
  const json& raw() const { return *j_; }
  bool is_null() const { return j_->is_null(); }

  bool has(std::string_view key) const { return j_->is_object() && j_->contains(key); }
  JsonNode at(std::string_view key) const {
    if (!j_->is_object()) fail("expected an object");
    auto it = j_->find(key);
    if (it == j_->end()) JsonNode(*j_, pointer_ + "/" + std::string(key), *source_).fail("missing");
    return JsonNode(*it, pointer_ + "/" + std::string(key), *source_);
  }
  std::optional<JsonNode> find(std::string_view key) const {
    if (!j_->is_object()) return std::nullopt;
    auto it = j_->find(key);
    if (it == j_->end() || it->is_null()) return std::nullopt;
    return JsonNode(*it, pointer_ + "/" + std::string(key), *source_);
  }
  JsonNode at(size_t i) const {
    if (!j_->is_array()) fail("expected an array");
    if (i >= j_->size()) fail("has " + std::to_string(j_->size()) + " entries, needs at least " + std::to_string(i + 1));
    return JsonNode((*j_)[i], pointer_ + "/" + std::to_string(i), *source_);
  }
  size_t array_size() const {
    if (!j_->is_array()) fail("expected an array");
    return j_->size();
  }
  bool boolean() const {
    if (!j_->is_boolean()) fail("expected true or false");
    return j_->get<bool>();
  }
  size_t size() const {
    if (!j_->is_array() && !j_->is_object()) fail("expected an array or object");
    return j_->size();
  }
  std::vector<std::string> keys() const {
    if (!j_->is_object()) fail("expected an object");
    std::vector<std::string> k;
    for (auto it = j_->begin(); it != j_->end(); ++it) k.push_back(it.key());
    return k;
  }
  double number() const {
    if (!j_->is_number()) fail(j_->is_null() ? "is null, expected a number" : "expected a number");
    const double v = j_->get<double>();
    if (!std::isfinite(v)) fail("is not finite");
    return v;
  }
  std::optional<double> number_or_null() const {
    if (j_->is_null()) return std::nullopt;
    return number();
  }
  std::string text() const {
    if (j_->is_string()) return j_->get<std::string>();
    if (j_->is_number_integer() || j_->is_number_unsigned() || j_->is_boolean()) return j_->dump();
    if (j_->is_number()) return j_->dump();
    fail("expected a string");
  }
  std::vector<double> numbers() const {
    if (!j_->is_array()) fail("expected an array of numbers");
    std::vector<double> v;
    v.reserve(j_->size());
    for (size_t i = 0; i < j_->size(); ++i) {
      // An element's node (its pointer's text) only for the complaint: a plot_samples array has thousands.
      const json& e = (*j_)[i];
      const double x = e.is_number() ? e.get<double>() : 0.0;
      if (!e.is_number() || !std::isfinite(x)) (void)at(i).number();
      v.push_back(x);
    }
    return v;
  }
  Eigen::Vector2d vec2() const {
    const std::vector<double> v = numbers();
    if (v.size() != 2) fail("expected 2 numbers, got " + std::to_string(v.size()));
    return {v[0], v[1]};
  }
  Eigen::Matrix2d mat2() const {
    Eigen::Matrix2d m;
    if (!j_->is_array() || j_->size() != 2) fail("expected a 2x2 matrix");
    for (int r = 0; r < 2; ++r) {
      const Eigen::Vector2d row = at(static_cast<size_t>(r)).vec2();
      m(r, 0) = row(0);
      m(r, 1) = row(1);
    }
    return m;
  }

 private:
  const json* j_;
  std::string pointer_;
  const std::string* source_;
};

inline std::string fixed(double v, int decimals) {
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;  // no "-0.000"
  return fixed_text(v, decimals);
}
inline std::string sig(double v, int digits) { return v == 0.0 ? std::string("0") : significant_text(v, digits); }

}  // namespace zbar::reports::detail
