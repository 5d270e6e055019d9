#pragma once
// The study report's reader, private to zbar::reports: the study document (tolerance's
// "zbar.study/1", documented in tolerance/study_json.hpp) read once into plain structures, with
// the number formats its tables and captions share. The tables are in study_tables.hpp, the
// figures in study_panels.hpp; study_report.cpp puts them on the page.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "json_node.hpp"
#include "zbar/reports/envelope.hpp"
#include "zbar/reports/study_report.hpp"
#include "zbar/tolerance/study.hpp"

namespace zbar::reports::study {

using json = nlohmann::ordered_json;

inline constexpr double kP95 = 0.95;
inline constexpr double kP9973 = 0.9973;

// The study reader: the shared one plus the study's ellipse blocks.
class Node : public detail::JsonNode<StudyFormatError> {
 public:
  using detail::JsonNode<StudyFormatError>::JsonNode;
  Node(const detail::JsonNode<StudyFormatError>& n) : detail::JsonNode<StudyFormatError>(n) {}  // NOLINT: implicit on purpose
  Node at(std::string_view key) const { return Node(JsonNode::at(key)); }
  Node at(size_t i) const { return Node(JsonNode::at(i)); }
  std::optional<Node> find(std::string_view key) const {
    if (auto n = JsonNode::find(key)) return Node(*n);
    return std::nullopt;
  }
  Ellipse ellipse() const { return {at("a").number(), at("b").number(), at("angle_deg").number()}; }
};

std::optional<double> optional_number(const Node& n, std::string_view key);

// ---- number formatting: fixed so that re-plotting reproduces the tables byte for byte ----

using detail::fixed;
using detail::sig;
inline std::string fixed_or_dash(const std::optional<double>& v, int decimals) { return v ? fixed(*v, decimals) : "—"; }
inline std::string sig_or_dash(const std::optional<double>& v, int digits) { return v ? sig(*v, digits) : "—"; }
std::string ratio_text(const std::optional<double>& num, const std::optional<double>& den);
inline std::string percent(double fraction, int decimals) { return fixed(100.0 * fraction, decimals) + " %"; }

// ---- the study, read once into plain structures ----

struct JointSamples {
  std::vector<double> dx, dy;
};

struct JointStats {
  std::string name;
  Eigen::Vector2d nominal = Eigen::Vector2d::Zero();
  Eigen::Vector2d mean_offset = Eigen::Vector2d::Zero();  // mean - nominal
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  Ellipse e95, e9973;
  std::optional<Eigen::Vector2d> max_dev;
  std::optional<Eigen::Matrix2d> dlm_cov;
  std::optional<JointSamples> samples;
};

struct ScalarStats {  // a named output with nominal / mean / std and optional extras
  std::string name;
  std::optional<double> nominal, mean, std, min, max, dlm_std;
  std::vector<double> samples;
};

struct PoseStats {
  size_t index = 0;
  double boom_cyl_mm = 0.0, bucket_cyl_mm = 0.0;
  std::optional<double> assembled_fraction;
  // Set when the nominal linkage does not assemble at this pose: the study then holds
  // no statistics for it.
  std::optional<std::string> nominal_status;
  std::vector<JointStats> joints;
  std::optional<Node> lift;  // the lift_capacity_kg block (of a pose read from the document)
  // Its nominal and std, which the table of every pose and the stroke map read: set with `lift`,
  // or from the result itself for a pose summarised without a document (summary_pose).
  bool has_lift = false;
  std::optional<double> lift_nominal, lift_std;
  std::optional<double> lift_dlm_std;
  std::vector<double> lift_samples;
  std::vector<ScalarStats> forces, links;
  std::optional<Node> rotations, dlm_rotations, contributions, contributions_regression;
  size_t sample_count = 0;
};

inline bool is_sampled(const std::string& method) { return method != "dlm"; }

ScalarStats scalar_stats(const Node& n, const std::string& name);

PoseStats read_pose(const Node& p, size_t index, const std::string& method);

// What read_pose gives of pose `index`'s summary in tolerance::to_json(result) (the members
// tolerance::keep_pose_summary keeps), taken from the result without the document: the same
// values (the document holds the result's doubles), checked as read_pose checks them, each
// complaint naming `source` and the JSON pointer the document would have.
PoseStats summary_pose(const tolerance::StudyResult& result, size_t index, const std::string& source);

std::string pose_heading(const PoseStats& p);

inline std::string pose_stem(const PoseStats& p) { return "pose" + std::to_string(p.index + 1); }

inline double sigma(const Eigen::Matrix2d& cov, int axis) { return std::sqrt(std::max(cov(axis, axis), 0.0)); }

// The largest |sigma_MC / sigma_DLM - 1| over the joints' axes, and where.
struct Agreement {
  double worst = 0.0;
  std::string where;
  bool any = false;
};
Agreement joint_agreement(const PoseStats& p);

const JointStats* largest_ellipse_joint(const PoseStats& p);

}  // namespace zbar::reports::study

