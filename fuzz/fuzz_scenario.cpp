// libFuzzer target: arbitrary bytes as a scenario file. Whatever parses must
// build its path, pass through the feasibility check and drive a few control
// periods of lombard2026 on the kinematic plant with finite numbers
// throughout (with its articulation plans on one input in eight). Anything else than a ScenarioError escaping, a sanitizer report
// or a non-finite value is a finding.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/sim/simulation.hpp"

namespace {

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_scenario: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hitchpilot;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario sc;
  try {
    sc = io::parse_scenario(text, "fuzz.json");
  } catch (const io::ScenarioError& e) {
    // A refusal must name a field.
    require(!e.field().empty(), "ScenarioError without a field");
    return 0;
  }

  const Path path(sc.path);  // parse_scenario built it once: it must build again
  const FeasibilityReport report = check_feasibility(path, sc.vehicle, feasibility_options(sc.vehicle, sc.predictive));
  require(!report.has_errors(), "parse_scenario accepted a path with a feasibility error");
  for (const auto& f : report.findings) require(std::isfinite(f.value) && !std::isnan(f.limit), "finding with NaN");

  // A few control periods only: the point is the numbers, not the maneuver.
  sc.duration_s = std::min(sc.duration_s, 10.0 * sc.control_period_s);
  // The articulation plans (beyond reach, and the join from an off-path
  // start, which nearly every input has) are IPOPT solves of tens to hundreds of ms:
  // run them on one input in eight, chosen by the input itself so that a
  // finding replays, and keep the parser's throughput for the rest.
  if (size % 8 != 0) sc.predictive.plan_beyond_reach = false;
  // A failing plan runs to its iteration limit: at the default 200 up to a
  // second natively, many under the sanitizers, a timeout rather than a
  // finding. Joins from starts within 1 m and 0.15 rad converge in under
  // 30 (docs/controller.md, "What building and resetting cost"); from
  // farther off some need more and fail at 50, which exercises the fallback
  // at a quarter of the cost.
  sc.predictive.plan_max_iterations = std::min(sc.predictive.plan_max_iterations, 50);
  const RunResult run = run_scenario(sc, "lombard2026", "kinematic");
  for (const TraceRow& row : run.trace) {
    require(std::isfinite(row.steer_command_rad) && std::isfinite(row.speed_command_mps), "non-finite command");
    require(std::abs(row.steer_command_rad) <= sc.vehicle.max_steer_rad + 1e-9, "steering beyond max_steer");
    require(std::isfinite(row.state.x_m) && std::isfinite(row.state.y_m) &&
                std::isfinite(row.state.articulation_rad),
            "non-finite vehicle state");
  }
  return 0;
}
