#include "interrupt_cleanup.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

#include "hitchpilot/io/run_output.hpp"

namespace hitchpilot::io::detail {

// Slots live in blocks that are added when the ones before are full and never
// freed, so the handler can walk them at any moment. A slot is claimed by a
// compare-and-swap (0 -> 1), filled, then published (2); the handler reads
// only published slots.
struct Slot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 holds a path
  PendingKind kind = PendingKind::kFile;
  char path[4096];
};

namespace {

constexpr std::size_t kSlotsPerBlock = 64;
struct Block {
  Slot slots[kSlotsPerBlock];
  std::atomic<Block*> next{nullptr};
};
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<Block*>::is_always_lock_free &&
              std::atomic<pid_t>::is_always_lock_free);

Block g_first;
std::atomic<pid_t> g_child{0};

Slot* claim() {
  for (Block* b = &g_first;; b = b->next.load()) {
    for (Slot& s : b->slots) {
      int expected = 0;
      if (s.state.compare_exchange_strong(expected, 1)) return &s;
    }
    if (!b->next.load()) {
      Block* fresh = new Block;
      Block* none = nullptr;
      if (!b->next.compare_exchange_strong(none, fresh)) delete fresh;  // another thread added one
    }
  }
}

}  // namespace

PendingPath::PendingPath(const std::filesystem::path& p, PendingKind kind) {
  const std::string& s = p.native();
  if (s.size() >= sizeof(Slot::path)) return;  // beyond PATH_MAX: written all the same, untracked
  slot_ = claim();
  slot_->kind = kind;
  std::memcpy(slot_->path, s.c_str(), s.size() + 1);
  slot_->state.store(2);
}

PendingPath& PendingPath::operator=(PendingPath&& other) noexcept {
  if (this != &other) {
    release();
    slot_ = other.slot_;
    other.slot_ = nullptr;
  }
  return *this;
}

void PendingPath::release() noexcept {
  if (slot_) slot_->state.store(0);
  slot_ = nullptr;
}

MadeFolders::MadeFolders(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  // One level at a time, as written ("a/../b" makes "a"): a folder is ours
  // only if our mkdir made it, so no folder that was there is ever removed.
  try {
    fs::path prefix;
    for (const fs::path& part : dir) {
      prefix /= part;
      if (part.empty() || part == "." || part == "..") continue;
      int err = 0;
      {
        // Registered before it exists, and without an interrupt between the
        // two: the handler must never rmdir a folder that was already there.
        const SignalsHeld held;
        PendingPath pending(prefix, PendingKind::kFolder);
        if (::mkdir(prefix.c_str(), 0777) == 0) {
          made_.insert(made_.begin(), prefix);  // deepest first
          pending_.push_back(std::move(pending));
        } else {
          err = errno;
        }
      }
      if (err == 0) continue;
      std::error_code ec;
      if (err != EEXIST) throw std::runtime_error("cannot create " + prefix.string() + ": " + std::strerror(err));
      if (!fs::is_directory(prefix, ec)) throw std::runtime_error(prefix.string() + " exists and is not a folder");
    }
  } catch (...) {
    remove_made();  // a throwing constructor gets no destructor call
    throw;
  }
}

MadeFolders::~MadeFolders() { remove_made(); }

void MadeFolders::remove_made() noexcept {
  std::error_code ec;
  for (const std::filesystem::path& p : made_) std::filesystem::remove(p, ec);  // only succeeds while empty
  made_.clear();
}

PendingChild::PendingChild(pid_t pid) noexcept { g_child.store(pid); }
PendingChild::~PendingChild() { g_child.store(0); }

SignalsHeld::SignalsHeld() noexcept {
  static_assert(sizeof(sigset_t) <= sizeof(old_) && alignof(sigset_t) <= 8);
  sigset_t held;
  sigemptyset(&held);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&held, sig);
  pthread_sigmask(SIG_BLOCK, &held, reinterpret_cast<sigset_t*>(old_));
}

SignalsHeld::~SignalsHeld() { pthread_sigmask(SIG_SETMASK, reinterpret_cast<const sigset_t*>(old_), nullptr); }

}  // namespace hitchpilot::io::detail

namespace hitchpilot::io {

void remove_pending_temporaries() noexcept {
  using detail::Block;
  using detail::PendingKind;
  // The child first: it would go on writing into the folder being emptied.
  if (const pid_t child = detail::g_child.load(); child > 0) {
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
  }
  auto each = [](PendingKind kind, auto&& f) {
    for (Block* b = &detail::g_first; b; b = b->next.load())
      for (detail::Slot& s : b->slots)
        if (s.state.load() == 2 && s.kind == kind) f(s.path);
  };
  each(PendingKind::kFile, [](const char* p) { ::unlink(p); });
  // A folder empties only once the folders inside it are gone: a few passes
  // cover any order of registration.
  for (int pass = 0; pass < 8; ++pass) each(PendingKind::kFolder, [](const char* p) { ::rmdir(p); });
}

}  // namespace hitchpilot::io
