#include "file_set.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "interrupt_cleanup.hpp"

namespace hitchpilot::io::detail {

namespace fs = std::filesystem;

namespace {

void system_rename(const fs::path& from, const fs::path& to, std::error_code& ec) { fs::rename(from, to, ec); }

// A second name for `final_path`, so that the final name is never missing
// while the set is replaced: a hard link, or a copy where the file system has
// no links. `NAME.old.<pid>` says whose it is; where that is longer than the
// file system allows a name to be (a long plot prefix), `.hitchpilot-old.<pid>`
// beside it instead. A name taken already (an earlier file a failed put-back
// kept, a killed process of this pid) is never reused. Empty when there is
// nothing to replace.
fs::path keep_previous(const fs::path& final_path, const std::string& pid, LinkFn link) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(final_path, ec);
  if (!fs::exists(st)) return {};
  bool short_name = false;
  for (int n = 0; n < 100;) {
    const std::string suffix = pid + (n ? "." + std::to_string(n) : std::string());
    fs::path keep = final_path;
    if (short_name)
      keep.replace_filename(".hitchpilot-old." + suffix);
    else
      keep += ".old." + suffix;
    int err = link(final_path.c_str(), keep.c_str()) == 0 ? 0 : errno;
    if (err != 0 && err != EEXIST && err != ENAMETOOLONG) {
      // No link here: a copy, which an existing name refuses as a link does.
      fs::copy_file(final_path, keep, ec);
      err = !ec ? 0 : ec == std::errc::file_exists ? EEXIST : ec == std::errc::filename_too_long ? ENAMETOOLONG : -1;
      if (err == -1)
        throw std::runtime_error("cannot keep " + final_path.string() + " while replacing it: " + ec.message());
    }
    if (err == 0) return keep;
    if (err == ENAMETOOLONG && !short_name) {
      short_name = true;  // the same number, under the short name
      continue;
    }
    if (err == ENAMETOOLONG)
      throw std::runtime_error("cannot keep " + final_path.string() + " while replacing it: " + std::strerror(err));
    ++n;  // taken
  }
  throw std::runtime_error("cannot keep " + final_path.string() + " while replacing it: no free name");
}

}  // namespace

void move_all_or_none(const std::vector<FileMove>& moves, const FileSetOps& ops) {
  const RenameFn rename = ops.rename ? ops.rename : system_rename;
  const LinkFn link = ops.link ? ops.link : ::link;
  const SignalsHeld held;
  std::vector<fs::path> previous(moves.size());
  auto drop_previous = [&previous] {
    std::error_code ec;
    for (const fs::path& p : previous)
      if (!p.empty()) fs::remove(p, ec);
  };
  std::size_t done = 0;
  // Puts back what the moves so far replaced; says which earlier file could
  // not be, and where it is kept.
  auto undo = [&] {
    std::error_code ec;
    std::string kept;
    for (std::size_t i = 0; i < done; ++i) {
      if (!previous[i].empty()) {
        rename(previous[i], moves[i].to, ec);
        if (!ec) {
          previous[i].clear();
          continue;
        }
        // Not put back: the earlier file stays under its second name, and
        // the new one goes, so no set mixes the two runs.
        kept += "; the earlier " + moves[i].to.string() + " is kept as " + previous[i].string();
        previous[i].clear();
      }
      fs::remove(moves[i].to, ec);
    }
    drop_previous();
    return kept;
  };
  try {
    // Every folder in a target's place is found before anything moves, so
    // such a set is refused whole.
    for (const FileMove& m : moves) {
      std::error_code ec;
      if (fs::is_directory(fs::symlink_status(m.to, ec)))
        throw std::runtime_error("cannot replace " + m.to.string() + ": it is a folder");
    }
    const std::string pid = std::to_string(static_cast<long>(::getpid()));
    for (std::size_t i = 0; i < moves.size(); ++i) previous[i] = keep_previous(moves[i].to, pid, link);
    for (; done < moves.size(); ++done) {
      std::error_code ec;
      rename(moves[done].from, moves[done].to, ec);
      if (ec)
        throw std::runtime_error("cannot rename " + moves[done].from.string() + " to " + moves[done].to.string() +
                                 ": " + ec.message());
    }
  } catch (const std::exception& e) {
    const std::string kept = undo();
    if (kept.empty()) throw;
    throw std::runtime_error(e.what() + kept);
  } catch (...) {
    (void)undo();
    throw;
  }
  drop_previous();
}

}  // namespace hitchpilot::io::detail
