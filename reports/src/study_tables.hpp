#pragma once
// The study report's tables, one function per table, from the structures of study_document.hpp.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "study_document.hpp"
#include "zbar/reports/page.hpp"

namespace zbar::reports::study {

Table settings_table(const Node& study, size_t pose_count, const StudyReportOptions& o, const std::string& method);

Table grid_table(const std::vector<PoseStats>& poses);

Table joint_spread_table(const PoseStats& p, bool sampled);

Table ellipse_table(const PoseStats& p);

Table lift_table(const PoseStats& p);

Table scalar_table(const std::string& caption, const std::vector<ScalarStats>& rows, int decimals, const std::string& unit);

// rotations_deg: {body: number | {field: number}}; shown as they come.
Table rotations_table(const Node& r, const std::optional<Node>& dlm);

std::vector<std::pair<std::string, double>> shares_of(const Node& output);

Table contributions_table(const Node& c, const std::string& caption);

}  // namespace zbar::reports::study
