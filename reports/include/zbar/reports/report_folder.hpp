#pragma once
// A report folder that always holds one whole report: the previous one or the new one, and
// nothing of another report's, without ever removing a file the report did not write.
//
// Each report ends by writing MANIFEST (kReportManifest, one relative path a line): the
// files it wrote. With it the next report knows which files are a previous report's and
// which are the user's.
//
// When the folder is absent, empty, or holds only a previous report (every file named by
// its manifest, or a temporary of a writer that no longer runs), the new report is built in
// a hidden sibling folder (".NAME.report.tmp.PID") and swapped in with one
// renameat2(RENAME_EXCHANGE): a reader, a killed writer or a zip sees the old report or the
// new one, whole. The old report, now at the sibling's name, is then removed.
//
// Otherwise (the folder has files of the user's, it is the working directory or one of its
// ancestors, or the file system cannot exchange), the report is built in a hidden folder
// inside it (".zbar-report.tmp.PID") and its files are renamed into place one by one, the
// figures before the page; the manifest is first widened to both reports' files, so a kill
// during those renames leaves nothing the next report does not know it wrote. Then the
// previous report's files the new one does not have are removed. Files not in a manifest are
// never touched.
//
// Staging folders of writers that no longer run are removed by the next report.

#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <string_view>

namespace zbar::reports {

inline constexpr std::string_view kReportManifest = ".zbar-report-files";

// Calls `build` with an empty folder to write the report's files into (any layout of
// regular files and subfolders), then puts them in `dir` as described above. Creates `dir`
// and its parents when absent. When `build` throws, nothing in `dir` changes and the
// staging folder is removed. Throws std::runtime_error naming `dir` when a file cannot be
// moved into place.
void write_report_folder(const std::filesystem::path& dir,
                         const std::function<void(const std::filesystem::path& staging)>& build);

// The files a report wrote into `dir` according to its manifest (relative, '/'-separated);
// empty when there is no manifest or it is not one this code wrote (an entry that is
// absolute, has "..", or is not a plain path).
std::set<std::string> report_files(const std::filesystem::path& dir);

}  // namespace zbar::reports
