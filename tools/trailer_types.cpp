// Trailer types on the dynamic plant with the default controller, no
// retuning (docs/trailer-types.md, made by scripts/trailer_types.sh).
// Usage: trailer_types SCENARIO_DIR [PLANT]   (PLANT: dynamic (default) or mujoco)

#include <algorithm>
#include <cstdio>
#include <memory>
#include <exception>
#include <string>
#include <vector>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

struct Type {
  const char* label;
  const char* preset;
  double length_m;  // overall trailer length, for the table
  int axles;
  double spread_m;
  std::vector<const char*> scenarios;  // shipped files with this geometry
};

enum class Judge { kSteady, kLineSteady, kEndPose };

Judge judge_of(const std::string& name) {
  if (name.rfind("line-", 0) == 0) return Judge::kLineSteady;
  if (name.rfind("circle-", 0) == 0) return Judge::kSteady;
  return Judge::kEndPose;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: trailer_types SCENARIO_DIR [PLANT]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const std::string plant = argc == 3 ? argv[2] : "dynamic";
  const std::vector<Type> types = {
      {"utility trailer (pickup)", "pickup", 3.5, 1, 0.0, {"short-trailer-lane-change"}},
      {"paper: pickup + 6.3 m trailer", "pickup", 7.3, 1, 0.0,
       {"line-backward", "circle-forward", "circle-backward", "docking", "docking-trailer-rear"}},
      {"paper geometry, tandem", "pickup", 7.3, 2, 0.9, {"line-backward", "circle-backward", "docking"}},
      {"farm tractor + tandem trailer", "farm-trailer", 5.5, 2, 1.0, {"cusps-farm-trailer"}},
      {"semi-trailer 13.6 m, tridem", "semi-trailer", 13.6, 3, 1.31, {"semi-trailer-dock"}},
  };
  std::printf("| trailer | L1 / L2 / M (m) | axles | load | scenario | end | lateral (m) | heading (rad) | limits |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  int failures = 0;
  for (const Type& t : types) {
    for (const char* name : t.scenarios) {
      for (bool loaded : {false, true}) {
        Scenario sc;
        try {
          sc = io::load_scenario_file(dir + "/" + name + ".json");
        } catch (const std::exception& e) {
          std::fprintf(stderr, "%s\n", e.what());
          return 2;
        }
        sc.plant = plant;
        sc.dynamic.preset = t.preset;
        sc.dynamic.trailer_axles = t.axles;
        if (t.axles > 1) sc.dynamic.axle_spread_m = t.spread_m;
        if (!loaded) sc.dynamic.payload_mass_kg = 0.0;
        const DynamicParams p = resolve_dynamic_params(sc.vehicle, sc.dynamic);
        const Judge j = judge_of(name);
        const char* kind = j == Judge::kEndPose ? "final" : "steady";
        auto judge = [&](const RunSummary& s, double& lat, double& head) {
          bool ok = s.reached_end && !s.jackknifed;
          if (j == Judge::kEndPose) {
            lat = s.lateral_error.final_abs, head = s.heading_error.final_abs;
            return ok && lat <= 0.05 && head <= 0.01;
          }
          lat = s.lateral_error.steady_state, head = s.heading_error.steady_state;
          return ok && lat <= (j == Judge::kLineSteady ? 0.03 : 0.02) && (j == Judge::kLineSteady || head <= 0.03);
        };
        const RunResult r = run_scenario(sc);
        const RunSummary& s = r.summary;
        double lat = 0, head = 0;
        const bool ok = judge(s, lat, head);
        if (!ok) ++failures;
        std::printf("| %s, %.1f m | %.2f / %.2f / %.2f | %d | %s (%.0f kg) | %s | %s | %s %.4f | %s %.4f | %s |\n",
                    t.label, t.length_m, sc.vehicle.tractor_wheelbase_m, sc.vehicle.trailer_wheelbase_m,
                    sc.vehicle.hitch_offset_m, t.axles, loaded ? "loaded" : "empty", p.m2, name,
                    s.end_reason.c_str(), kind, lat, kind, head, ok ? "met" : "**missed**");
        std::fflush(stdout);
      }
    }
  }
  std::printf("\n%d of the rows above miss a limit.\n", failures);
  return 0;
}
