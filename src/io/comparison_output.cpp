#include "hitchpilot/io/comparison_output.hpp"

#include <cstdio>
#include <map>
#include <set>

#include "hitchpilot/io/run_output.hpp"
#include "text_util.hpp"

namespace hitchpilot::io {

namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

const char* outcome(const RunSummary& s) {
  if (s.jackknifed) return "JACKKNIFE";
  if (!s.reached_end) return "no end";
  return "end";
}

}  // namespace

std::string comparison_csv(const std::vector<ComparisonRow>& rows) {
  std::string out =
      "scenario,controller,plant,reached_end,jackknifed,end_reason,sim_time,corrections,"
      "lateral_rms,lateral_max,lateral_steady_state,lateral_final,"
      "heading_rms,heading_max,heading_steady_state,heading_final,"
      "steer_rate_rms,step_time_median_us,step_time_p99_us\n";
  for (const ComparisonRow& r : rows) {
    const RunSummary& s = r.summary;
    out += s.scenario + "," + s.controller + "," + s.plant + "," + (s.reached_end ? "true" : "false") + "," +
           (s.jackknifed ? "true" : "false") + "," + s.end_reason + "," + fmt("%.3f", s.sim_time_s) + "," +
           std::to_string(s.corrections);
    for (const ErrorStats* e : {&s.lateral_error, &s.heading_error})
      for (double v : {e->rms, e->max_abs, e->steady_state, e->final_abs}) out += "," + fmt("%.6g", v);
    out += "," + fmt("%.6g", r.steer_rate_rms_radps) + "," + fmt("%.3f", s.step_time_us.median) + "," +
           fmt("%.3f", s.step_time_us.p99) + "\n";
  }
  return out;
}

std::string comparison_markdown(const std::vector<ComparisonRow>& rows, const std::string& machine) {
  // One table per scenario keeps each table narrow enough to read.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const ComparisonRow*>> by_scenario;
  for (const ComparisonRow& r : rows) {
    if (!by_scenario.count(r.summary.scenario)) order.push_back(r.summary.scenario);
    by_scenario[r.summary.scenario].push_back(&r);
  }
  std::string out;
  for (const std::string& name : order) {
    const auto& list = by_scenario[name];
    // The name is any JSON string: the Markdown gets no control character.
    out += "#### " + detail::printable(name, true) + " (plant: " + list.front()->summary.plant + ")\n\n";
    out +=
        "| controller | outcome | lateral rms / max / steady / final (mm) | heading rms / steady / final (mrad) | "
        "corrections | steer rate rms (rad/s) | call median / p99 (us) |\n";
    out += "|---|---|---|---|---|---|---|\n";
    for (const ComparisonRow* r : list) {
      const RunSummary& s = r->summary;
      const ErrorStats& e = s.lateral_error;
      const ErrorStats& h = s.heading_error;
      out += "| " + s.controller + " | " + outcome(s) + (s.reached_end || s.jackknifed ? "" : " (" + s.end_reason + ")") +
             " | " + fmt("%.1f", 1e3 * e.rms) + " / " + fmt("%.1f", 1e3 * e.max_abs) + " / " +
             fmt("%.1f", 1e3 * e.steady_state) + " / " + fmt("%.1f", 1e3 * e.final_abs) + " | " +
             fmt("%.1f", 1e3 * h.rms) + " / " + fmt("%.1f", 1e3 * h.steady_state) + " / " +
             fmt("%.1f", 1e3 * h.final_abs) + " | " + std::to_string(s.corrections) + " | " +
             fmt("%.3f", r->steer_rate_rms_radps) + " | " + fmt("%.1f", s.step_time_us.median) + " / " +
             fmt("%.1f", s.step_time_us.p99) + " |\n";
    }
    out += "\n";
  }
  out += "Outcome: `end` reached the end of the path and stopped; `JACKKNIFE` left the safe articulation range "
         "(the run stops there, so its errors cover only the time before); `no end` ran out of time or stopped "
         "for another reason (given). Errors are those of the trailer's control point; steady = mean |error| over "
         "the last 20 s. Call time: wall clock of one controller call.\n\n";
  out += "Machine: " + machine + "\n";
  return out;
}

void write_comparison(const std::vector<ComparisonRow>& rows, const std::string& machine, const std::string& dir) {
  write_files_atomically(dir, {{"comparison.csv", comparison_csv(rows)},
                               {"comparison.md", comparison_markdown(rows, machine)}});
}

}  // namespace hitchpilot::io
