#include "zbar/reports/report_folder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "zbar/reports/io.hpp"

namespace zbar::reports {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kManifestHeader = "# zbar report: the files it wrote; the next report into this folder replaces them";
constexpr std::string_view kInnerStaging = ".zbar-report.tmp.";

bool process_runs(long pid) { return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

// The pid of a name "PREFIX<pid>", or 0 when the name is not one.
long pid_after(const std::string& name, std::string_view prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return 0;
  long pid = 0;
  const char* first = name.data() + prefix.size();
  const char* last = name.data() + name.size();
  const auto r = std::from_chars(first, last, pid);
  return r.ec == std::errc() && r.ptr == last && pid > 0 ? pid : 0;
}

bool of_a_dead_writer(long pid) { return pid > 0 && pid != static_cast<long>(::getpid()) && !process_runs(pid); }

// A ".NAME.tmp.PID" file write_file_atomically left when its writer was killed.
bool stale_temporary(const std::string& name) {
  if (name.empty() || name[0] != '.') return false;
  const std::size_t at = name.rfind(".tmp.");
  if (at == std::string::npos || at == 0) return false;
  return of_a_dead_writer(pid_after(name.substr(at), ".tmp."));
}

void remove_stale_staging(const fs::path& folder, std::string_view prefix) {
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code dir_ec;
    if (!it->is_directory(dir_ec) || it->is_symlink(dir_ec)) continue;
    if (!of_a_dead_writer(pid_after(name, prefix))) continue;
    // Everything in a staging folder is a report's: what it was building, or, killed after
    // the exchange, the previous report it was removing.
    std::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

bool plain_relative(const std::string& entry) {
  if (entry.empty() || entry.front() == '/' || entry.back() == '/') return false;
  const fs::path p(entry);
  for (const fs::path& part : p) {
    const std::string s = part.string();
    if (s.empty() || s == "." || s == "..") return false;
  }
  return entry.find("//") == std::string::npos && entry.find('\0') == std::string::npos;
}

std::string manifest_text(const std::set<std::string>& files) {
  std::string text(kManifestHeader);
  text += '\n';
  for (const std::string& f : files) text += f + "\n";
  return text;
}

// Every regular file under `root` but the manifest, relative and '/'-separated.
std::set<std::string> files_under(const fs::path& root) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file() || e.is_symlink()) continue;
    const std::string rel = e.path().lexically_relative(root).generic_string();
    if (rel != kReportManifest) out.insert(rel);
  }
  return out;
}

// Whether `dir` holds nothing but a previous report (so swapping it out loses nothing).
bool holds_only_a_report(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (fs::is_empty(dir, ec) && !ec) return true;
  const std::set<std::string> listed = report_files(dir);
  if (listed.empty()) return false;
  std::set<std::string> folders;
  for (const std::string& f : listed)
    for (fs::path p = fs::path(f).parent_path(); !p.empty(); p = p.parent_path()) folders.insert(p.generic_string());
  fs::recursive_directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string rel = it->path().lexically_relative(dir).generic_string();
    const std::string name = it->path().filename().string();
    std::error_code kind_ec;
    if (it->is_symlink(kind_ec)) return false;
    if (it->is_directory(kind_ec)) {
      if (folders.count(rel) != 0) continue;
      if (it.depth() == 0 && of_a_dead_writer(pid_after(name, kInnerStaging))) {
        it.disable_recursion_pending();
        continue;
      }
      return false;
    }
    if (rel == kReportManifest || listed.count(rel) != 0 || stale_temporary(name)) continue;
    return false;
  }
  return !ec;
}

// Swapping `dir` out would strand this process (or its shell) in the old folder.
bool holds_the_working_directory(const fs::path& dir) {
  std::error_code ec;
  const fs::path cwd = fs::canonical(fs::current_path(ec), ec);
  if (ec) return true;
  const fs::path rel = cwd.lexically_relative(dir);
  return !rel.empty() && *rel.begin() != "..";
}

void move_file(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (!ec) return;
  if (ec != std::errc::cross_device_link)
    throw std::runtime_error(to.string() + ": cannot move the report's file into place: " + ec.message());
  write_file_atomically(to, [&](const fs::path& tmp) { fs::copy_file(from, tmp, fs::copy_options::overwrite_existing); });
}

// Whether a folder on the way from `dir` to its file `rel` is a symbolic link (its file may
// be anywhere, so it is not removed).
bool through_a_link(const fs::path& dir, const std::string& rel) {
  std::error_code ec;
  for (fs::path up = fs::path(rel).parent_path(); !up.empty(); up = up.parent_path())
    if (fs::is_symlink(fs::symlink_status(dir / up, ec))) return true;
  return false;
}

// The files of `staging` renamed into `dir` one by one, the page (top-level .html) last.
void commit_in_place(const fs::path& staging, const fs::path& dir) {
  const std::set<std::string> previous = report_files(dir);
  const std::set<std::string> now = files_under(staging);
  std::set<std::string> both = previous;
  both.insert(now.begin(), now.end());
  const fs::path manifest = dir / kReportManifest;
  write_file_atomically(manifest, manifest_text(both));
  std::vector<std::string> order;
  for (const std::string& f : now)
    if (!(f.find('/') == std::string::npos && fs::path(f).extension() == ".html")) order.push_back(f);
  for (const std::string& f : now)
    if (f.find('/') == std::string::npos && fs::path(f).extension() == ".html") order.push_back(f);
  for (const std::string& f : order) {
    fs::create_directories((dir / f).parent_path());
    move_file(staging / f, dir / f);
  }
  write_file_atomically(manifest, manifest_text(now));
  for (const std::string& f : previous) {
    if (now.count(f) != 0) continue;
    std::error_code ec;
    const fs::path p = dir / f;
    if (!fs::is_regular_file(fs::symlink_status(p, ec)) || through_a_link(dir, f)) continue;
    fs::remove(p, ec);
    // Its folders go too once empty (fs::remove leaves a folder that is not).
    for (fs::path up = fs::path(f).parent_path(); !up.empty(); up = up.parent_path()) fs::remove(dir / up, ec);
  }
}

// False when the staging folder cannot be made (a parent folder that cannot be written).
bool make_staging(const fs::path& staging) {
  std::error_code ec;
  fs::remove_all(staging, ec);  // a same-named one can only be a dead writer's with this pid
  return fs::create_directory(staging, ec) && !ec;
}

void build_into(const fs::path& staging, const std::function<void(const fs::path&)>& build) {
  std::error_code ec;
  try {
    build(staging);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

}  // namespace

std::set<std::string> report_files(const fs::path& dir) {
  std::ifstream in(dir / kReportManifest, std::ios::binary);
  if (!in) return {};
  std::string line;
  if (!std::getline(in, line) || line != kManifestHeader) return {};
  std::set<std::string> out;
  while (std::getline(in, line)) {
    if (!plain_relative(line) || line == kReportManifest) return {};
    out.insert(line);
  }
  return out;
}

void write_report_folder(const fs::path& dir, const std::function<void(const fs::path&)>& build) {
  std::error_code ec;
  fs::path target = fs::absolute(dir).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  // Through a symbolic link to the folder: the link stays, its target is replaced.
  if (fs::exists(target, ec)) target = fs::canonical(target);
  if (fs::exists(target, ec) && !fs::is_directory(target, ec))
    throw std::runtime_error(dir.string() + ": exists and is not a directory");
  const fs::path parent = target.parent_path();
  const std::string name = target.filename().string();
  fs::create_directories(parent);
  const std::string sibling_prefix = "." + name + ".report.tmp.";
  remove_stale_staging(parent, sibling_prefix);
  const bool existed = fs::exists(target, ec);
  if (existed) remove_stale_staging(target, kInnerStaging);

  const std::string pid = std::to_string(::getpid());
  const fs::path sibling = parent / (sibling_prefix + pid);
  // The swap needs a sibling, so a folder that can be written in a parent that cannot is
  // written in place.
  if (!name.empty() && parent != target && !holds_the_working_directory(target) && holds_only_a_report(target) &&
      make_staging(sibling)) {
    const fs::path& staging = sibling;
    build_into(staging, build);
    try {
      write_file_atomically(staging / kReportManifest, manifest_text(files_under(staging)));
    } catch (...) {
      fs::remove_all(staging, ec);
      throw;
    }
    if (!existed) {
      if (::rename(staging.c_str(), target.c_str()) == 0) return;
    } else {
      fs::permissions(staging, fs::status(target, ec).permissions(), ec);
      if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
        // The folder was a report's alone when the drawing began; a file the user put in it
        // since (the drawing takes seconds) must not go with the previous report.
        if (holds_only_a_report(staging)) {
          fs::remove_all(staging, ec);  // the previous report
          return;
        }
        // Exchanged back, the new report goes in file by file beside the user's files, below.
        if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0)
          throw std::runtime_error(dir.string() + ": a file appeared in the folder while the report was drawn, and the previous "
                                   "report (with that file) could not be put back from " + staging.string());
      }
    }
    // No exchange here (a file system without it, a mount point, a folder made meanwhile):
    // the files go in one by one.
    try {
      fs::create_directories(target);
      commit_in_place(staging, target);
    } catch (...) {
      fs::remove_all(staging, ec);
      throw;
    }
    fs::remove_all(staging, ec);
    return;
  }

  fs::create_directories(target);
  const fs::path staging = target / (std::string(kInnerStaging) + pid);
  if (!make_staging(staging)) throw std::runtime_error(dir.string() + ": cannot create the folder " + staging.string());
  build_into(staging, build);
  try {
    commit_in_place(staging, target);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  fs::remove_all(staging, ec);
}

}  // namespace zbar::reports
