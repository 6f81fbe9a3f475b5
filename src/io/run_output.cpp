#include "hitchpilot/io/run_output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "file_set.hpp"
#include "interrupt_cleanup.hpp"
#include "text_util.hpp"

namespace hitchpilot::io {

namespace {

namespace fs = std::filesystem;

// The spec's columns first, in the spec's order; ours only after them, so a
// reader that indexes columns by position keeps working.
constexpr std::string_view kTraceHeader =
    "t,x,y,heading,articulation,steer,speed,mode,lateral_error,heading_error,"
    "steer_command,speed_command,articulation_target,segment,control_x,control_y\n";

// 9 significant digits: below the noise of any physical quantity here, and
// to_chars is locale-independent, so the output is byte-for-byte repeatable.
void append_number(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  out.append(buf, r.ptr);
}

void append_row(std::string& out, const TraceRow& r) {
  auto num = [&out](double v) {
    append_number(out, v);
    out += ',';
  };
  num(r.t_s);
  num(r.state.x_m);
  num(r.state.y_m);
  num(r.state.heading_rad);
  num(r.state.articulation_rad);
  num(r.steer_rad);
  num(r.speed_mps);
  out += to_string(r.mode);
  out += ',';
  num(r.lateral_error_m);
  num(r.heading_error_rad);
  num(r.steer_command_rad);
  num(r.speed_command_mps);
  num(r.articulation_target_rad);
  out += std::to_string(r.segment);
  out += ',';
  num(r.control_point.x_m);
  append_number(out, r.control_point.y_m);
  out += '\n';
}

// Streams the CSV in chunks, so a long run never needs the whole text in memory.
void emit_trace(const RunResult& run, const std::function<void(std::string_view)>& sink) {
  constexpr std::size_t kChunkBytes = 1 << 20;
  std::string chunk(kTraceHeader);
  chunk.reserve(kChunkBytes + 512);
  for (const TraceRow& row : run.trace) {
    append_row(chunk, row);
    if (chunk.size() >= kChunkBytes) {
      sink(chunk);
      chunk.clear();
    }
  }
  sink(chunk);
}

nlohmann::ordered_json stats_json(const ErrorStats& s) {
  nlohmann::ordered_json j;
  j["rms"] = s.rms;
  j["max_abs"] = s.max_abs;
  j["final"] = s.final_abs;
  j["steady_state"] = s.steady_state;
  return j;
}

std::string errno_text(int err) { return std::strerror(err); }

// A file written in full under a temporary name, renamed into place by
// commit() or, with others as one set, by commit_all().
class TempFile {
 public:
  TempFile(fs::path final_path) : final_(std::move(final_path)) {
    // The pid keeps two concurrent runs into one folder from sharing a temporary.
    temp_ = final_;
    temp_ += ".tmp." + std::to_string(static_cast<long>(::getpid()));
    // Tracked before it exists, in a section: an interrupt between the two,
    // or a handler on another thread removing the temporaries meanwhile,
    // leaves nothing either.
    {
      const detail::SignalsHeld held;
      pending_ = detail::PendingPath(temp_, detail::PendingKind::kFile);
      file_ = std::fopen(temp_.c_str(), "wb");
    }
    if (!file_) throw std::runtime_error("cannot create " + temp_.string() + ": " + errno_text(errno));
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (file_) std::fclose(file_);
    if (!committed_) {
      std::error_code ec;
      fs::remove(temp_, ec);
    }
  }

  void write(std::string_view data) {
    if (data.empty()) return;
    if (std::fwrite(data.data(), 1, data.size(), file_) != data.size())
      throw std::runtime_error("cannot write " + temp_.string() + ": " + errno_text(errno));
  }

  /// Flushes to disk and closes; the data is complete under the temporary name.
  void finish() {
    const bool ok = std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0;
    const int err = errno;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (!ok || !closed) throw std::runtime_error("cannot write " + temp_.string() + ": " + errno_text(err));
  }

  /// Renames this file alone into place (one rename: atomic without help).
  void commit() {
    std::error_code ec;
    fs::rename(temp_, final_, ec);
    if (ec) throw std::runtime_error("cannot rename " + temp_.string() + " to " + final_.string() + ": " +
                                     ec.message());
    moved();
  }

  /// Called once the file is under its final name: it is no longer ours to remove.
  void moved() noexcept {
    committed_ = true;
    pending_.release();
  }

  const fs::path& temp_path() const { return temp_; }
  const fs::path& final_path() const { return final_; }

 private:
  fs::path final_, temp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
  detail::PendingPath pending_;
};

}  // namespace

std::string trace_csv(const RunResult& run) {
  std::string out;
  out.reserve(kTraceHeader.size() + run.trace.size() * 160);
  emit_trace(run, [&out](std::string_view s) { out += s; });
  return out;
}

std::string summary_json(const RunSummary& s) {
  // ordered_json keeps the spec's field order, which makes the file easy to
  // read and diffs between runs stable.
  nlohmann::ordered_json j;
  j["scenario"] = s.scenario;
  j["controller"] = s.controller;
  j["plant"] = s.plant;
  j["reached_end"] = s.reached_end;
  j["jackknifed"] = s.jackknifed;
  j["sim_time"] = s.sim_time_s;
  j["corrections"] = s.corrections;
  j["lateral_error"] = stats_json(s.lateral_error);
  j["heading_error"] = stats_json(s.heading_error);
  j["step_time_us"] = {{"median", s.step_time_us.median}, {"p99", s.step_time_us.p99}};
  j["end_reason"] = s.end_reason;
  j["end_distance"] = s.end_distance_m;
  j["end_retries"] = s.end_retries;
  if (s.solver)
    j["solver"] = {{"solves", s.solver->solves},
                   {"failures", s.solver->failures},
                   {"not_converged", s.solver->not_converged},
                   {"cold_starts", s.solver->cold_starts},
                   {"iterations", s.solver->iterations}};
  // Replace invalid UTF-8 in the scenario name rather than failing the run.
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

std::string human_summary(const RunSummary& s) {
  std::string out;
  char line[256];
  auto add = [&](const char* format, auto... args) {
    std::snprintf(line, sizeof line, format, args...);
    out += line;
  };
  // The name is any JSON string: no control character reaches the terminal.
  out += "scenario " + detail::printable(s.scenario, true) + ", controller " + s.controller + ", plant " + s.plant +
         "\n";
  if (s.jackknifed)
    add("result:         JACKKNIFE at t = %.2f s (articulation left the safe range; run stopped)\n",
        s.sim_time_s);
  else if (s.reached_end)
    add("result:         reached the end of the path at t = %.2f s\n", s.sim_time_s);
  else
    out += "result:         did not reach the end (" + s.end_reason + ")\n";
  add("sim time:       %.2f s\n", s.sim_time_s);
  add("corrections:    %d\n", s.corrections);
  if (s.end_retries > 0) add("end retries:    %d\n", s.end_retries);
  auto errors = [&](const char* label, const ErrorStats& e, double scale, const char* unit) {
    add("%s rms %.1f, max %.1f, final %.1f, steady state %.1f %s\n", label, e.rms * scale, e.max_abs * scale,
        e.final_abs * scale, e.steady_state * scale, unit);
  };
  errors("lateral error: ", s.lateral_error, 1e3, "mm");
  errors("heading error: ", s.heading_error, 1e3, "mrad");
  add("step time:      median %.1f us, p99 %.1f us\n", s.step_time_us.median, s.step_time_us.p99);
  if (s.solver)
    add("solver:         %ld solves, %ld failed, %ld at the iteration limit, %ld cold starts\n", s.solver->solves,
        s.solver->failures, s.solver->not_converged, s.solver->cold_starts);
  return out;
}

namespace {

// Creates `root` (and any missing parents), runs `body`, and if that throws
// removes the folders this call created again, so a failure leaves nothing.
template <typename Body>
void in_output_folder(const std::string& dir, Body&& body) {
  if (dir.empty()) throw std::runtime_error("output folder: empty path");
  const fs::path root(dir);
  detail::MadeFolders made(root);
  body(root);
  made.keep();
}

// Renames every finished temporary into place, the set whole or not at all
// (detail::move_all_or_none).
void commit_all(const std::vector<TempFile*>& files) {
  std::vector<detail::FileMove> moves;
  moves.reserve(files.size());
  for (const TempFile* f : files) moves.push_back({f->temp_path(), f->final_path()});
  // One section for the moves and the end of their tracking: an interrupt
  // between the two finds nothing of ours under the temporary names.
  const detail::SignalsHeld held;
  detail::move_all_or_none(moves);
  for (TempFile* f : files) f->moved();
}

void write_set(const fs::path& root, const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::unique_ptr<TempFile>> temps;
  std::vector<TempFile*> order;
  for (const auto& [name, content] : files) {
    temps.push_back(std::make_unique<TempFile>(root / name));
    temps.back()->write(content);
    temps.back()->finish();
    order.push_back(temps.back().get());
  }
  commit_all(order);
}

}  // namespace

namespace {
void write_run_files(const RunResult& run, const std::string& dir, const std::string_view* scenario_json_text) {
  in_output_folder(dir, [&](const fs::path& root) {
    // The trace is streamed: a long run is never held in memory as one string.
    TempFile trace(root / "trace.csv");
    emit_trace(run, [&trace](std::string_view s) { trace.write(s); });
    trace.finish();
    TempFile summary(root / "summary.json");
    summary.write(summary_json(run.summary));
    summary.finish();
    std::optional<TempFile> scenario;
    if (scenario_json_text) {
      scenario.emplace(root / kRunScenarioFile);
      scenario->write(*scenario_json_text);
      scenario->finish();
    }
    // Without its summary the new trace would pass for a whole result.
    std::vector<TempFile*> set{&trace, &summary};
    if (scenario) set.push_back(&*scenario);
    commit_all(set);
  });
}
}  // namespace

void write_run_output(const RunResult& run, const std::string& dir) { write_run_files(run, dir, nullptr); }

void write_run_output(const RunResult& run, const std::string& dir, std::string_view scenario_json_text) {
  write_run_files(run, dir, &scenario_json_text);
}

namespace {

// `p` as the writers will reach it: its existing part as written (the
// system follows any links in it), the rest with its ".." taken lexically,
// as MadeFolders makes it ("new/../../x" makes "new", then writes in "../x").
fs::path as_reached(const fs::path& p) {
  fs::path existing, rest;
  std::error_code ec;
  for (const fs::path& part : p) {
    if (rest.empty()) {
      const fs::path next = existing / part;
      if (fs::exists(fs::symlink_status(next, ec))) {
        existing = next;
        continue;
      }
    }
    rest /= part;
  }
  return rest.empty() ? p : existing / rest.lexically_normal();
}

}  // namespace

void check_can_create(const std::string& path) {
  if (path.empty()) throw std::runtime_error("cannot create a file there: empty path");
  const fs::path target = as_reached(path);
  fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  const std::string suffix = ".tmp." + std::to_string(static_cast<long>(::getpid()));
  fs::path probe;
  if (fs::is_directory(folder, ec)) {
    probe = target;  // the writers' own temporary: a name too long for it is caught too
    probe += suffix;
  } else {
    while (!folder.empty() && !fs::exists(fs::symlink_status(folder, ec))) {
      const fs::path up = folder.parent_path();
      if (up == folder) break;
      folder = up;
    }
    if (folder.empty()) folder = ".";
    probe = folder / (".hitchpilot-probe" + suffix);
    // The folders still to be made, and the file's temporary, must each be
    // a name the file system takes.
    const long name_max = ::pathconf(folder.c_str(), _PC_NAME_MAX);
    const fs::path missing = target.lexically_relative(folder);
    std::size_t left = static_cast<std::size_t>(std::distance(missing.begin(), missing.end()));
    for (const fs::path& part : missing) {
      const std::size_t length = part.native().size() + (--left == 0 ? suffix.size() : 0);
      if (name_max > 0 && length > static_cast<std::size_t>(name_max))
        throw std::runtime_error("cannot create a file there: " + errno_text(ENAMETOOLONG));
    }
  }
  const detail::PendingPath pending(probe, detail::PendingKind::kFile);
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    if (err == EEXIST) return;  // a stale temporary of that name: the folder takes files
    throw std::runtime_error("cannot create a file there: " + errno_text(err));
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

void write_files_atomically(const std::string& dir,
                            const std::vector<std::pair<std::string, std::string>>& files) {
  in_output_folder(dir, [&](const fs::path& root) {
    // Sub-folders a name asks for ("worst/3.json") are made here and, like
    // the root, removed again if the set cannot be written whole.
    std::vector<std::unique_ptr<detail::MadeFolders>> made;
    try {
      for (const auto& file : files)
        made.push_back(std::make_unique<detail::MadeFolders>((root / file.first).parent_path()));
      write_set(root, files);
    } catch (...) {
      while (!made.empty()) made.pop_back();  // the last made first: an earlier one may hold it
      throw;
    }
    for (auto& m : made) m->keep();
  });
}

void write_file_atomically(const std::string& path, std::string_view data) {
  if (path.empty()) throw std::runtime_error("output file: empty path");
  const fs::path parent = fs::path(path).parent_path();
  in_output_folder(parent.empty() ? std::string(".") : parent.string(), [&](const fs::path&) {
    TempFile file{fs::path(path)};
    file.write(data);
    file.finish();
    const detail::SignalsHeld held;
    file.commit();
  });
}

void write_run_scenario(const std::string& scenario_json_text, const std::string& dir) {
  write_file_atomically((fs::path(dir) / kRunScenarioFile).string(), scenario_json_text);
}

}  // namespace hitchpilot::io
