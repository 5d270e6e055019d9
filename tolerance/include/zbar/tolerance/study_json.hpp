#pragma once
// The study as JSON (the layout `zbar study --json` writes and the reports module reads)
// and as a per-pose CSV summary. Lengths mm, angles deg, masses kg, forces N; joint
// deviations relative to the nominal pose.

#include <string>

#include <nlohmann/json.hpp>

#include "zbar/tolerance/study.hpp"

namespace zbar::tolerance {

nlohmann::ordered_json to_json(const StudyResult& result);
std::string summary_csv(const StudyResult& result);

}  // namespace zbar::tolerance
