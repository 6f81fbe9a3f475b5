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
      "steer_rate_rms,step_time_median_us,step_time_p99_us,solver_solves,solver_failures,solver_not_converged\n";
  for (const ComparisonRow& r : rows) {
    const RunSummary& s = r.summary;
    // The name is any JSON string: commas, quotes and line breaks are quoted.
    detail::append_csv_field(out, s.scenario);
    out += "," + s.controller + "," + s.plant + "," + (s.reached_end ? "true" : "false") + "," +
           (s.jackknifed ? "true" : "false") + ",";
    detail::append_csv_field(out, s.end_reason);
    out += "," + fmt("%.3f", s.sim_time_s) + "," +
           std::to_string(s.corrections);
    for (const ErrorStats* e : {&s.lateral_error, &s.heading_error})
      for (double v : {e->rms, e->max_abs, e->steady_state, e->final_abs}) out += "," + fmt("%.6g", v);
    out += "," + fmt("%.6g", r.steer_rate_rms_radps) + "," + fmt("%.3f", s.step_time_us.median) + "," +
           fmt("%.3f", s.step_time_us.p99);
    // Empty for a controller without a solver.
    out += s.solver ? "," + std::to_string(s.solver->solves) + "," + std::to_string(s.solver->failures) + "," +
                          std::to_string(s.solver->not_converged)
                    : std::string(",,,");
    out += "\n";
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
    // A solver that misses is a finding the table would hide: its counts.
    for (const ComparisonRow* r : list) {
      const RunSummary& s = r->summary;
      if (!s.solver) continue;
      const SolverCounts& k = *s.solver;
      out += "\n" + s.controller + " solver: " + std::to_string(k.solves) + " solves, " + std::to_string(k.failures) +
             " failed (result not used), " + std::to_string(k.not_converged) + " at the iteration limit (used), " +
             std::to_string(k.cold_starts) + " cold starts, " +
             fmt("%.2f", k.solves ? static_cast<double>(k.iterations) / static_cast<double>(k.solves) : 0.0) +
             " iterations per solve.\n";
    }
    out += "\n";
  }
  out += "Outcome: `end` reached the end of the path and stopped; `JACKKNIFE` left the safe articulation range "
         "(the run stops there, so its errors cover only the time before); `no end` ran out of time or stopped "
         "for another reason (given). Errors are those of the trailer's control point; steady = mean |error| over "
         "the last 20 s. Call time: wall clock of one controller call (step()); what a controller does when it is "
         "built or reset is not in it: lombard2026's IPOPT plans (tens to hundreds of ms per planned segment and "
         "per start plan; `hitchpilot params` prints them), while the NMPC's cold first solve is in its first "
         "call. lombard2026 is the paper's method with this project's extensions at their defaults "
         "(docs/controller.md; docs/ablation.md has it without them); the trailer cascades' gains are chosen "
         "in docs/peer-tuning.md, the NMPC's in docs/nmpc.md.\n\n";
  out += "Machine: " + machine + "\n";
  return out;
}

void write_comparison(const std::vector<ComparisonRow>& rows, const std::string& machine, const std::string& dir) {
  write_files_atomically(dir, {{"comparison.csv", comparison_csv(rows)},
                               {"comparison.md", comparison_markdown(rows, machine)}});
}

}  // namespace hitchpilot::io
