#include "interrupt_cleanup.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <limits>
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
// Sections that hold the signals (SignalsHeld), on every thread, and the
// signal taken meanwhile by a thread that does not hold them (a library's
// worker thread), for the last section to end to raise again. A handler
// that ends the process sets the count to kEnding from 0: a section that
// would start then waits for the end instead.
std::atomic<int> g_held_sections{0};
std::atomic<int> g_deferred_signal{0};
constexpr int kEnding = std::numeric_limits<int>::min() / 2;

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
  // The mask holds a signal sent to this thread; the count makes a handler
  // on any other thread wait for the section too (defer_interrupt).
  if (g_held_sections.fetch_add(1) < 0) {
    // A handler on another thread is removing the temporaries and ending
    // the process: renaming now would race it. Wait for the end.
    for (;;) ::pause();
  }
}

SignalsHeld::~SignalsHeld() {
  g_held_sections.fetch_sub(1);
  pthread_sigmask(SIG_SETMASK, reinterpret_cast<const sigset_t*>(old_), nullptr);
  // The last section to end raises a signal another thread deferred; to the
  // process, not this thread, which may block it by its own choice.
  if (g_held_sections.load() == 0)
    if (const int sig = g_deferred_signal.exchange(0); sig != 0) ::kill(::getpid(), sig);
}

int deferred_signal() noexcept { return g_deferred_signal.load(); }

}  // namespace hitchpilot::io::detail

namespace hitchpilot::io {

namespace {

// Ctrl-C or a kill during a write: the temporaries go, then the signal takes
// its default course (the exit status still says which signal it was).
void on_interrupt(int sig) {
  if (defer_interrupt(sig)) return;
  remove_pending_temporaries();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

bool defer_interrupt(int sig) noexcept {
  using detail::g_held_sections;
  for (;;) {
    int sections = g_held_sections.load();
    if (sections < 0) return true;  // another handler is ending the process
    if (sections == 0) {
      // No section: this handler ends the process, and none may start.
      if (g_held_sections.compare_exchange_strong(sections, detail::kEnding)) return false;
      continue;
    }
    detail::g_deferred_signal.store(sig);
    if (g_held_sections.load() != 0) return true;
    // The sections ended between the two reads: if the last one to end did
    // not take the signal (exactly one of the two exchanges gets it), it is
    // this handler's again.
    if (detail::g_deferred_signal.exchange(0) == 0) return true;
  }
}

void install_interrupt_cleanup() noexcept {
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigfillset(&sa.sa_mask);  // one cleanup at a time
  // A handler that defers returns: the call it interrupted on that thread
  // goes on rather than failing with EINTR.
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    // A signal the caller ignores (nohup, a background job) stays ignored.
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler != SIG_IGN) ::sigaction(sig, &sa, nullptr);
  }
}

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
