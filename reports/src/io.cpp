#include "zbar/reports/io.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <system_error>

namespace zbar::reports {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int err) { return std::strerror(err); }

fs::path folder_of(const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); }

// The file a write of `path` lands in: through a symbolic link, its target.
fs::path resolved_target(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_symlink(path, ec)) return path;
  const fs::path resolved = fs::weakly_canonical(path, ec);
  return ec ? path : resolved;
}

std::string temporary_prefix(const fs::path& target) { return "." + target.filename().string() + ".tmp."; }

bool process_runs(long pid) { return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

void remove_stale_temporaries(const fs::path& target) {
  const std::string prefix = temporary_prefix(target);
  std::error_code ec;
  fs::directory_iterator it(folder_of(target), ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    long pid = 0;
    const char* first = name.data() + prefix.size();
    const char* last = name.data() + name.size();
    const auto r = std::from_chars(first, last, pid);
    if (r.ec != std::errc() || r.ptr != last || pid <= 0) continue;
    if (pid == static_cast<long>(::getpid()) || process_runs(pid)) continue;
    std::error_code ignored;
    fs::remove(it->path(), ignored);
  }
}

bool write_all(int fd, std::string_view content, int& err) {
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      return false;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

// An unnamed file in `dir`, or -1 when the file system has none (errno says why).
int open_unnamed(const fs::path& dir) { return ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666); }

bool unnamed_unsupported(int err) { return err == EOPNOTSUPP || err == EISDIR || err == EINVAL; }

}  // namespace

fs::path temporary_path_for(const fs::path& target) {
  remove_stale_temporaries(target);
  return folder_of(target) / (temporary_prefix(target) + std::to_string(::getpid()));
}

void write_file_atomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write) {
  const fs::path target = resolved_target(path);
  const fs::path dir = folder_of(target);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(path.string() + ": directory " + dir.string() + " does not exist");
  const fs::path tmp = temporary_path_for(target);
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(path.string() + ": cannot rename the temporary file into place: " + ec.message());
  }
}

void write_file_atomically(const fs::path& path, std::string_view content) {
  const fs::path target = resolved_target(path);
  const fs::path dir = folder_of(target);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(path.string() + ": directory " + dir.string() + " does not exist");
  if (fs::is_directory(target, ec)) throw std::runtime_error(path.string() + ": is a directory");
  const fs::path tmp = temporary_path_for(target);
  auto fail = [&](const std::string& what, int err) {
    throw std::runtime_error(path.string() + ": " + what + ": " + errno_text(err));
  };

  int fd = open_unnamed(dir);
  bool named = false;
  if (fd < 0 && !unnamed_unsupported(errno)) fail("cannot create a file in " + dir.string(), errno);
  int err = 0;
  if (fd >= 0) {
    if (!write_all(fd, content, err)) {
      ::close(fd);
      fail("write failed", err);
    }
    // Give the finished file its temporary name; a same-named file can only be a stale one
    // of an earlier process that had this pid.
    const std::string self = "/proc/self/fd/" + std::to_string(fd);
    int linked = ::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW);
    if (linked != 0 && errno == EEXIST) {
      ::unlink(tmp.c_str());
      linked = ::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW);
    }
    const int link_err = errno;
    if (::close(fd) != 0 && linked == 0) {
      err = errno;
      ::unlink(tmp.c_str());
      fail("write failed", err);
    }
    if (linked != 0) {
      if (link_err != ENOENT) fail("cannot create " + tmp.string(), link_err);
      fd = -1;  // no /proc: write it again under its name
    } else {
      named = true;
    }
  }
  if (!named) {
    fd = ::open(tmp.c_str(), O_CREAT | O_TRUNC | O_WRONLY | O_CLOEXEC, 0666);
    if (fd < 0) fail("cannot create " + tmp.string(), errno);
    const bool ok = write_all(fd, content, err);
    if (::close(fd) != 0 && ok) err = errno;
    if (!ok || err != 0) {
      ::unlink(tmp.c_str());
      fail("write failed", err);
    }
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    err = errno;
    ::unlink(tmp.c_str());
    fail("cannot rename the temporary file into place", err);
  }
}

namespace {
void check(const nlohmann::ordered_json& j, const std::string& where) {
  if (j.is_number_float()) {
    if (!std::isfinite(j.get<double>())) throw std::logic_error("non-finite number at JSON path '" + where + "'");
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) check(it.value(), where + "/" + it.key());
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) check(j[i], where + "/" + std::to_string(i));
  }
}
}  // namespace

void require_finite(const nlohmann::ordered_json& j) { check(j, ""); }

std::string to_json_text(const nlohmann::ordered_json& j, int indent) {
  require_finite(j);
  return j.dump(indent) + "\n";
}

namespace {

// Empty when a file can be created in `dir`, else why not. Creating one is the only honest
// test (permission bits say nothing for root, nor about read-only mounts or /proc).
std::string cannot_create_in(const fs::path& dir) {
  int fd = open_unnamed(dir);
  if (fd >= 0) {
    ::close(fd);
    return {};
  }
  if (!unnamed_unsupported(errno)) return errno_text(errno);
  const fs::path probe = dir / (".zbar-write-probe.tmp." + std::to_string(::getpid()));
  fd = ::open(probe.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, 0600);
  if (fd < 0) return errno_text(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

void check_one(const OutputPath& o) {
  const std::string where = "option " + o.option + ": " + o.path.string() + ": ";
  auto refuse = [&](const std::string& why) { throw OutputPathError(where + why); };
  std::error_code ec;
  if (o.kind == OutputPath::Kind::File) {
    const std::string name = o.path.filename().string();
    if (name.empty() || name == "." || name == "..") refuse("names a folder, not a file");
    const fs::path target = resolved_target(o.path);
    const fs::file_status st = fs::status(target, ec);
    if (fs::is_directory(st)) refuse("is a directory, not a file");
    if (fs::exists(st) && !fs::is_regular_file(st)) refuse("exists and is not a regular file (it would be replaced)");
    const fs::path dir = folder_of(target);
    const fs::file_status ds = fs::status(dir, ec);
    if (!fs::exists(ds)) refuse("the folder " + dir.string() + " does not exist");
    if (!fs::is_directory(ds)) refuse(dir.string() + " is not a folder");
    if (const std::string why = cannot_create_in(dir); !why.empty())
      refuse("cannot write in the folder " + dir.string() + " (" + why + ")");
    return;
  }
  const fs::file_status st = fs::status(o.path, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) refuse("exists and is not a directory");
    if (const std::string why = cannot_create_in(o.path); !why.empty()) refuse("cannot write in it (" + why + ")");
    return;
  }
  // It will be created: its nearest existing ancestor must be a folder that can be written.
  fs::path ancestor = fs::absolute(o.path, ec);
  while (ancestor.has_relative_path() && !fs::exists(fs::status(ancestor, ec))) ancestor = ancestor.parent_path();
  if (!fs::is_directory(ancestor, ec)) refuse(ancestor.string() + " is not a folder, so the directory cannot be created");
  if (const std::string why = cannot_create_in(ancestor); !why.empty())
    refuse("cannot create it in " + ancestor.string() + " (" + why + ")");
}

// Two spellings of one file compare equal once made absolute and normal; symbolic links are
// followed as far as they exist.
fs::path identity(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(p, ec);
  return ec ? fs::absolute(p, ec).lexically_normal() : c;
}

}  // namespace

void check_outputs(const std::vector<OutputPath>& outputs, const std::vector<fs::path>& inputs) {
  for (const OutputPath& o : outputs)
    if (!o.path.empty()) check_one(o);
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const OutputPath& o = outputs[i];
    if (o.path.empty() || o.kind != OutputPath::Kind::File) continue;
    const fs::path id = identity(o.path);
    for (std::size_t k = 0; k < i; ++k)
      if (!outputs[k].path.empty() && outputs[k].kind == OutputPath::Kind::File && identity(outputs[k].path) == id)
        throw OutputPathError("option " + o.option + ": " + o.path.string() + ": is also the " + outputs[k].option +
                              " file");
    for (const fs::path& in : inputs)
      if (!in.empty() && identity(in) == id)
        throw OutputPathError("option " + o.option + ": " + o.path.string() +
                              ": is the input file " + in.string() + ", which would be overwritten");
  }
}

}  // namespace zbar::reports
