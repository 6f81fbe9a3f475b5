#pragma once
// What an interrupted command must not leave behind: the temporaries of the
// writes in progress, the folders made for them, a plotting child process.
// remove_pending_temporaries() (run_output.hpp) undoes them from a signal
// handler, so everything here is kept where the handler can read it without
// a lock or an allocation.

#include <sys/types.h>

#include <filesystem>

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

/// A child the handler kills and reaps before removing the files it writes.
class PendingChild {
 public:
  explicit PendingChild(pid_t pid) noexcept;
  ~PendingChild();
  PendingChild(const PendingChild&) = delete;
  PendingChild& operator=(const PendingChild&) = delete;
};

/// Holds SIGINT, SIGTERM and SIGHUP on this thread while alive: a set of
/// renames is made whole before an interrupt is taken.
class SignalsHeld {
 public:
  SignalsHeld() noexcept;
  ~SignalsHeld();
  SignalsHeld(const SignalsHeld&) = delete;
  SignalsHeld& operator=(const SignalsHeld&) = delete;

 private:
  unsigned char old_[128];  // a sigset_t, kept opaque here
};

}  // namespace hitchpilot::io::detail
