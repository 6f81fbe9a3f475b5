#include "atomic_write.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace hitchpilot::io {

namespace fs = std::filesystem;

namespace {

void write_synced(const fs::path& path, const std::string& content) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot create " + path.string() + ": " + std::strerror(errno));
  const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size() && std::fflush(f) == 0 &&
                  ::fsync(::fileno(f)) == 0;
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(err));
}

}  // namespace

void write_files_atomically(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files) {
  if (dir.empty()) throw std::runtime_error("output folder: empty path");
  const fs::path root(dir);
  std::vector<fs::path> created_dirs, temps, committed;
  for (fs::path p = root; !p.empty() && !fs::exists(p); p = p.parent_path()) {
    created_dirs.push_back(p);
    if (p == p.parent_path()) break;
  }
  const std::string suffix = ".tmp." + std::to_string(static_cast<long>(::getpid()));
  try {
    std::error_code ec;
    fs::create_directories(root, ec);
    if (ec) throw std::runtime_error("cannot create " + root.string() + ": " + ec.message());
    if (!fs::is_directory(root)) throw std::runtime_error(root.string() + " exists and is not a folder");
    for (const auto& [name, content] : files) {
      temps.push_back(root / (name + suffix));
      write_synced(temps.back(), content);
    }
    for (std::size_t i = 0; i < files.size(); ++i) {
      const fs::path final_path = root / files[i].first;
      fs::rename(temps[i], final_path, ec);
      if (ec) throw std::runtime_error("cannot rename " + temps[i].string() + ": " + ec.message());
      committed.push_back(final_path);
    }
  } catch (...) {
    std::error_code ec;
    for (const fs::path& p : temps) fs::remove(p, ec);
    for (const fs::path& p : committed) fs::remove(p, ec);
    for (const fs::path& p : created_dirs) fs::remove(p, ec);  // only while empty
    throw;
  }
}

}  // namespace hitchpilot::io
