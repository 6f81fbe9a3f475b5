#pragma once
// Writing a run's results: DIR/trace.csv and DIR/summary.json as
// scenario-format.md fixes them, plus a human summary for terminals.

#include <string>

#include "hitchpilot/sim/simulation.hpp"

namespace hitchpilot::io {

std::string trace_csv(const RunResult& run);
std::string summary_json(const RunSummary& summary);
std::string human_summary(const RunSummary& summary);

/// Creates `dir` if needed and writes both files so that either both appear
/// complete or none is left behind (temporary files, then rename). Throws
/// std::runtime_error naming the path on failure.
void write_run_output(const RunResult& run, const std::string& dir);

}  // namespace hitchpilot::io
