#pragma once
// The study as a document, in the one place that defines it: `zbar study --json` writes
// to_json(result), zbar::reports reads it back to draw the page, and summary_csv is the
// per-pose CSV of `zbar study --csv`. Keys are written in the order below
// (nlohmann::ordered_json); numbers are finite.
//
// "zbar.study/1" (lengths mm, angles deg, masses kg, forces N; joint deviations relative to
// the nominal pose):
//   format        "zbar.study/1"
//   machine       the machine's name
//   method        "mc" | "qmc" | "lhs" | "dlm" (ToString(Method)); model "bore" | "joint"
//   samples, seed samples (0 for dlm), the seed
//   tolerance     {distribution ("normal" | "uniform-disk" | "uniform-square"), radius_mm,
//                  containment, truncated, sigma_mm (normal only), overrides {joint: radius_mm}}
//   replicates    qmc and lhs only
//   poses         [{boom_cyl_mm, bucket_cyl_mm, assembled_fraction, and either nominal_status
//                  (the pose does not assemble) or:
//                  joints {J: {nominal, mean, cov, ellipse95 {a, b, angle_deg}, max_dev*, std,
//                          ellipse9973, se* {mean, std}}},
//                  lift_capacity_kg {nominal, mean, std, min*, max*, q00135, q99865, se_mean*,
//                          se_std*, q00135_ci*, q99865_ci*, count*} or null,
//                  cylinder_force_N {boom, bucket}, link_lengths_mm {"<body>:<J1>-<J2>"}:
//                          {nominal, mean, std, min*, max*, se_mean*, se_std*},
//                  rotations_deg {body}: {nominal, mean, std, se_mean*, se_std*},
//                  contributions {output: {input: share}}, contributions_regression*,
//                  dlm {joints {J: {cov}}, lift_capacity_kg {std} or null,
//                       cylinder_force_N {boom, bucket: {std}}, link_lengths_mm, rotations_deg},
//                  plot_samples* {count, joints {J: {dx, dy}}, lift_capacity_kg,
//                       cylinder_force_N {boom, bucket}, link_lengths_mm}}]
// Keys marked * appear in sampled studies only (method other than dlm; plot_samples only when
// plot samples were kept). Inputs are bores ("boom:F") in the bore model, joints ("F") in the
// joint model.

#include <functional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "zbar/tolerance/study.hpp"

namespace zbar::tolerance {

inline constexpr char kStudyFormat[] = "zbar.study/1";

nlohmann::ordered_json to_json(const StudyResult& result);
// The same document as text without building it: the bytes of to_json(result).dump(indent)
// and a newline (what reports::to_json_text writes), handed to `sink` in pieces (the
// study-level members, then one pose at a time), so that neither a tree nor the whole text
// is ever held. Throws std::logic_error on a non-finite number, as to_json_text does.

// A pose's summary: the members a study-wide overview reads (the report's table of every pose,
// its stroke maps and its machine check) and no more: pose, boom_cyl_mm, bucket_cyl_mm,
// assembled_fraction, nominal_status, joints {J: {nominal, mean, cov, ellipse95, max_dev,
// ellipse9973}}, lift_capacity_kg, dlm {joints, lift_capacity_kg}. A 100x100 grid of whole
// poses is over a gigabyte in memory; of summaries, about a tenth of that.
// keep_pose_summary reduces a pose of the document to its summary in place (members of a
// wrong type are left for the reader to refuse); to_json(result, detailed) is the document
// with the summary of every pose k for which detailed(k) is false, the same tree as
// keep_pose_summary would leave of to_json(result) (Study.SummaryPosesAreTheReducedWholeOnes).
void keep_pose_summary(nlohmann::ordered_json& pose);
nlohmann::ordered_json to_json(const StudyResult& result, const std::function<bool(std::size_t)>& detailed);
// The document with null in place of every pose k for which detailed(k) is false: for a reader
// that takes those poses' summaries from the result itself (reports::build_study_page of a
// StudyResult), so that no tree is built for them at all.
nlohmann::ordered_json to_json_detailed_only(const StudyResult& result, const std::function<bool(std::size_t)>& detailed);

// The poses' text is formatted in blocks of poses_per_block on `threads` threads (0: all cores;
// TBB's), at most two blocks per thread held, and handed to `sink` in order, from the calling
// thread or one of TBB's, one call at a time: the bytes are the same for any threads and block
// (Study.StreamedJsonEqualsTheWholeDocument). Throws std::invalid_argument on threads < 0 or a
// block of 0.
void write_json_text(const StudyResult& result, int indent, const std::function<void(std::string_view)>& sink, int threads = 1,
                     std::size_t poses_per_block = 32);
std::string summary_csv(const StudyResult& result);

}  // namespace zbar::tolerance
