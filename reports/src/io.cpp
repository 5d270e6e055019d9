#include "zbar/reports/io.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <system_error>

#include <unistd.h>

namespace zbar::reports {

void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(const std::filesystem::path& temporary)>& write) {
  namespace fs = std::filesystem;
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(path.string() + ": directory " + dir.string() + " does not exist");
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp." + std::to_string(::getpid()));
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(path.string() + ": cannot rename the temporary file into place: " + ec.message());
  }
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  write_file_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path.string() + ": cannot create " + tmp.string());
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw std::runtime_error(path.string() + ": write failed");
  });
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

}  // namespace zbar::reports
