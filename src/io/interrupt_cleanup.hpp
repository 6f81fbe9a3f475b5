#pragma once
// What an interrupted command must not leave behind: the temporaries of the
// writes in progress, the folders made for them, a plotting child process.
// remove_pending_temporaries() (run_output.hpp) undoes them from a signal
// handler, so everything here is kept where the handler can read it without
// a lock or an allocation.

#include <sys/types.h>

#include <filesystem>
#include <vector>

namespace hitchpilot::io::detail {

enum class PendingKind { kFile, kFolder };

/// Registers a path the handler removes (a file: unlink; a folder: rmdir,
/// which leaves it when not empty) until release() or destruction.
class PendingPath {
 public:
  PendingPath() = default;
  PendingPath(const std::filesystem::path& p, PendingKind kind);
  PendingPath(PendingPath&& other) noexcept : slot_(other.slot_) { other.slot_ = nullptr; }
  PendingPath& operator=(PendingPath&& other) noexcept;
  PendingPath(const PendingPath&) = delete;
  PendingPath& operator=(const PendingPath&) = delete;
  ~PendingPath() { release(); }
  void release() noexcept;

 private:
  struct Slot* slot_ = nullptr;
};

/// Makes `dir` and its missing parents; unless keep() is called, removes
/// those it made again when destroyed (each only while empty), and so does
/// an interrupt meanwhile. A dangling symbolic link counts as existing (it is
/// the caller's, not ours to remove). Throws std::runtime_error naming the
/// folder when it cannot be made or is not a folder.
class MadeFolders {
 public:
  explicit MadeFolders(const std::filesystem::path& dir);
  ~MadeFolders();
  MadeFolders(const MadeFolders&) = delete;
  MadeFolders& operator=(const MadeFolders&) = delete;
  void keep() noexcept { made_.clear(), pending_.clear(); }

 private:
  void remove_made() noexcept;
  std::vector<std::filesystem::path> made_;  // deepest first
  std::vector<PendingPath> pending_;
};

/// A child the handler kills and reaps before removing the files it writes.
class PendingChild {
 public:
  explicit PendingChild(pid_t pid) noexcept;
  ~PendingChild();
  PendingChild(const PendingChild&) = delete;
  PendingChild& operator=(const PendingChild&) = delete;
};

/// Holds SIGINT, SIGTERM and SIGHUP while alive: a set of renames is made
/// whole before an interrupt is taken. This thread blocks them; a handler
/// that runs on another thread meanwhile defers the signal
/// (io::defer_interrupt), and the last section to end raises it again.
class SignalsHeld {
 public:
  SignalsHeld() noexcept;
  ~SignalsHeld();
  SignalsHeld(const SignalsHeld&) = delete;
  SignalsHeld& operator=(const SignalsHeld&) = delete;

 private:
  alignas(8) unsigned char old_[128];  // a sigset_t (128 bytes, 8-aligned on glibc), kept opaque here
};

/// The signal a handler deferred and no section has raised yet, else 0 (for tests).
int deferred_signal() noexcept;

}  // namespace hitchpilot::io::detail
