// Children for the kill tests: a zbar run started without a shell, so that its pid is the
// process to kill, with its output discarded, and a look at which files it holds open.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace zbar::test {

inline pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

inline int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

inline bool exited(pid_t pid) {
  int status = 0;
  return ::waitpid(pid, &status, WNOHANG) == pid;
}

// Whether the process has a file open under `dir`: a named file by its name, an unnamed
// temporary (O_TMPFILE) as "DIR/#INODE (deleted)".
inline bool writing_into(pid_t pid, const std::filesystem::path& dir) {
  std::error_code ec;
  const std::string prefix = dir.string() + "/";
  for (std::filesystem::directory_iterator it("/proc/" + std::to_string(pid) + "/fd", ec), end; !ec && it != end;
       it.increment(ec)) {
    std::error_code lec;
    const std::filesystem::path target = std::filesystem::read_symlink(it->path(), lec);
    if (!lec && target.string().rfind(prefix, 0) == 0) return true;
  }
  return false;
}

}  // namespace zbar::test
