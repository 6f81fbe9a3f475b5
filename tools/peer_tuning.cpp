// The evidence behind the trailer cascades' default gains (docs/peer-tuning.md):
// pure-pursuit-trailer and stanley-trailer over a grid of geometry-scaled
// gains, on the committed random sweep (each sample's own rig scales the
// gains), then at their earlier and present defaults on sweeps that played
// no part in the choice (each on its own plant), and on the shipped
// scenarios; lombard2026 at its defaults for reference. Prints Markdown.
// Run: scripts/peer_tuning.sh
//
// A setting is a pair of factors:
//   pure-pursuit-trailer: lookahead = A L2,                   hitch_gain = B / L1
//   stanley-trailer:      stanley_trailer_gain = C |v| / (2 L2), hitch_gain = B / L1
// chosen on the first sweep by: fewest jackknifes, then most runs that reach
// the end, then most successes (within 5 cm of the end point, docs/sweep.md).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/io/sweep_io.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/sweep/sweep.hpp"
#include "job_pool.hpp"

using namespace hitchpilot;

namespace {

struct Setting {
  double first = 0.0;  ///< A (look-ahead per L2) or C (Stanley gain per |v| / (2 L2))
  double hitch = 0.0;  ///< B (hitch gain times L1)
  enum Kind { kGrid, kDefaults, kEarlier } kind = kGrid;
};

// The cascades' defaults before 2026-12-18: look-ahead max(0.8 L2, 2 L1),
// hitch gain 1 / L1, Stanley gain |v| / (2 L2).
void apply(const std::string& controller, const Setting& s, Scenario& sc) {
  const double L1 = sc.vehicle.tractor_wheelbase_m, L2 = sc.vehicle.trailer_wheelbase_m;
  BaselineParams& b = sc.baseline;
  if (s.kind == Setting::kDefaults) return;
  if (s.kind == Setting::kEarlier) {
    b.hitch_gain_per_m = 1.0 / L1;
    if (controller == "pure-pursuit-trailer") b.lookahead_m = std::max(0.8 * L2, 2.0 * L1);
    else b.stanley_trailer_gain_per_s = std::abs(sc.speed_mps) / (2.0 * L2);
    return;
  }
  b.hitch_gain_per_m = s.hitch / L1;
  if (controller == "pure-pursuit-trailer") b.lookahead_m = s.first * L2;
  else b.stanley_trailer_gain_per_s = s.first * std::abs(sc.speed_mps) / (2.0 * L2);
}

struct Tally {
  int jackknifes = 0, reached = 0, successes = 0, runs = 0;
  Quantiles lateral_rms;
};

Tally tally(const std::vector<RunSummary>& runs) {
  Tally t;
  std::vector<double> rms;
  for (const RunSummary& s : runs) {
    ++t.runs;
    t.jackknifes += s.jackknifed;
    t.reached += s.reached_end && !s.jackknifed;
    t.successes += sweep_success(s);
    rms.push_back(s.lateral_error.rms);
  }
  t.lateral_rms = quantiles(rms);
  return t;
}

// Ranked first = better, by the rule in the header comment.
bool better(const Tally& a, const Tally& b) {
  if (a.jackknifes != b.jackknifes) return a.jackknifes < b.jackknifes;
  if (a.reached != b.reached) return a.reached > b.reached;
  return a.successes > b.successes;
}

// Every sample of the spec on its first plant, as `hitchpilot sweep` runs it.
std::vector<RunSummary> run_sweep_with(const SweepSpec& spec, const std::string& controller, const Setting& s) {
  std::vector<RunSummary> out(spec.runs);
  tools::for_each_job(spec.runs, [&](std::size_t i) {
    try {
      SweepSample sample = make_sample(spec, i);
      sample.scenario.controller = controller;
      sample.scenario.plant = spec.plants.front();
      apply(controller, s, sample.scenario);
      out[i] = run_scenario(sample.scenario).summary;
    } catch (const std::exception&) {
      out[i] = RunSummary{};  // a rig the controller or plant refuses: not a success
      out[i].end_reason = "setup-error";
    }
  });
  return out;
}

std::string label(const std::string& controller, const Setting& s) {
  if (s.kind == Setting::kDefaults) return "defaults";
  if (s.kind == Setting::kEarlier) return "earlier defaults";
  char buf[96];
  std::snprintf(buf, sizeof buf, controller == "pure-pursuit-trailer" ? "A %.1f, B %.1f" : "C %.1f, B %.1f",
                s.first, s.hitch);
  return buf;
}

void print_row(const std::string& name, const Tally& t, const char* note = "") {
  std::printf("| %s%s | %d | %d | %d | %.0f / %.0f / %.0f |\n", name.c_str(), note, t.jackknifes, t.reached,
              t.successes, 1e3 * t.lateral_rms.p50, 1e3 * t.lateral_rms.p90, 1e3 * t.lateral_rms.p99);
}

void table_head() {
  std::printf("| setting | jackknifes | reached the end | successes (5 cm) | lateral rms p50 / p90 / p99 (mm) |\n");
  std::printf("|---|---|---|---|---|\n");
}

}  // namespace

int main(int argc, char** argv) {
  SweepSpec choose;
  std::vector<SweepSpec> checks;
  std::vector<Scenario> scenarios;
  try {
    int i = 1;
    if (argc < 2) throw std::invalid_argument("usage: peer_tuning CHOOSE_SWEEP.json CHECK_SWEEP.json... -- SCENARIO.json...");
    choose = io::load_sweep_spec(argv[i++]).spec;
    for (; i < argc && std::string(argv[i]) != "--"; ++i) checks.push_back(io::load_sweep_spec(argv[i]).spec);
    for (++i; i < argc; ++i) scenarios.push_back(io::load_scenario_file(argv[i]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  const std::vector<std::string> peers = {"pure-pursuit-trailer", "stanley-trailer"};
  const std::vector<double> hitch = {1.0, 1.4, 2.0, 3.0, 4.0};
  auto grid_of = [&](const std::string& c) {
    std::vector<Setting> g;
    const std::vector<double> firsts =
        c == "pure-pursuit-trailer" ? std::vector<double>{0.6, 0.8, 1.0, 1.2} : std::vector<double>{0.5, 1.0, 2.0, 4.0};
    for (double a : firsts)
      for (double b : hitch) g.push_back({a, b});
    return g;
  };

  std::printf("Chosen on `%s` (%zu runs, seed %llu, kinematic plant; each sample's rig scales the gains), by\n",
              choose.name.c_str(), choose.runs, static_cast<unsigned long long>(choose.seed));
  std::printf("fewest jackknifes, then most runs reaching the end, then most successes. A: look-ahead / L2;\n");
  std::printf("B: hitch gain x L1; C: Stanley gain / (|v| / (2 L2)), 1 = damping 0.7.\n\n");
  const Tally lombard = tally(run_sweep_with(choose, "lombard2026", {0, 0, Setting::kDefaults}));
  std::vector<Setting> chosen(peers.size());
  for (std::size_t p = 0; p < peers.size(); ++p) {
    const std::string& c = peers[p];
    std::printf("#### %s\n\n", c.c_str());
    table_head();
    print_row("lombard2026, defaults (reference)", lombard);
    const std::vector<Setting> grid = grid_of(c);
    std::vector<Tally> tallies;
    for (const Setting& s : grid) tallies.push_back(tally(run_sweep_with(choose, c, s)));
    const std::size_t best =
        static_cast<std::size_t>(std::min_element(tallies.begin(), tallies.end(), better) - tallies.begin());
    chosen[p] = grid[best];
    print_row(label(c, {0, 0, Setting::kEarlier}), tally(run_sweep_with(choose, c, {0, 0, Setting::kEarlier})));
    const Tally library = tally(run_sweep_with(choose, c, {0, 0, Setting::kDefaults}));
    const Tally& best_tally = tallies[best];
    const bool same = library.jackknifes == best_tally.jackknifes && library.reached == best_tally.reached &&
                      library.successes == best_tally.successes && library.lateral_rms.p50 == best_tally.lateral_rms.p50;
    print_row(label(c, {0, 0, Setting::kDefaults}), library,
              same ? " (the library's, = chosen)" : " (the library's: NOT the chosen setting)");
    for (std::size_t i = 0; i < grid.size(); ++i)
      print_row(label(c, grid[i]), tallies[i], i == best ? " (chosen)" : "");
    std::printf("\n");
  }

  // Sweeps that chose nothing. A sweep of the same seed draws the same rigs,
  // starts and noises for the same index (docs/sweep.md), so it checks the
  // other ranges only; another seed draws other ones; another plant adds
  // what the kinematic model leaves out.
  for (const SweepSpec& check : checks) {
    std::printf("#### Checked on `%s` (%zu runs, seed %llu%s, %s plant), which chose nothing\n\n", check.name.c_str(),
                check.runs, static_cast<unsigned long long>(check.seed),
                check.seed == choose.seed ? ", the choice's seed: the same draws over other ranges" : "",
                check.plants.front().c_str());
    table_head();
    print_row("lombard2026, defaults", tally(run_sweep_with(check, "lombard2026", {0, 0, Setting::kDefaults})));
    for (const std::string& c : peers)
      for (const Setting& s : {Setting{0, 0, Setting::kEarlier}, Setting{0, 0, Setting::kDefaults}})
        print_row(c + ", " + label(c, s), tally(run_sweep_with(check, c, s)),
                  s.kind == Setting::kDefaults ? " (the library's)" : "");
    std::printf("\n");
  }

  // The shipped scenarios: each peer at its earlier and present defaults,
  // and at the grid's best for that scenario alone (an optimum per case no
  // user of one setting gets, the peers' most favourable reading).
  std::printf("#### The shipped scenarios: lateral rms (mm)\n\n");
  std::printf("N: the end not reached or a jackknife. Per scenario best: the grid setting with the lowest rms\n");
  std::printf("among those that finish it.\n\n");
  std::printf("| scenario | lombard2026 |");
  for (const std::string& c : peers) std::printf(" %s earlier / defaults / per scenario best |", c.c_str());
  std::printf("\n|---|---|");
  for (std::size_t p = 0; p < peers.size(); ++p) std::printf("---|");
  std::printf("\n");
  struct Cell {
    bool finished = false;
    double rms = 0.0;
  };
  auto run_one = [](const Scenario& base, const std::string& c, const Setting& s) {
    Scenario sc = base;
    apply(c, s, sc);
    try {
      const RunSummary r = run_scenario(sc, c, "kinematic").summary;
      return Cell{r.reached_end && !r.jackknifed, r.lateral_error.rms};
    } catch (const std::exception&) {
      return Cell{false, std::numeric_limits<double>::quiet_NaN()};
    }
  };
  auto text = [](const Cell& x) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.1f%s", 1e3 * x.rms, x.finished ? "" : " N");
    return std::string(buf);
  };
  std::vector<std::string> rows(scenarios.size());
  tools::for_each_job(scenarios.size(), [&](std::size_t i) {
    const Scenario& sc = scenarios[i];
    std::string row = "| " + sc.name + " | " + text(run_one(sc, "lombard2026", {0, 0, Setting::kDefaults})) + " |";
    for (const std::string& c : peers) {
      const Cell earlier = run_one(sc, c, {0, 0, Setting::kEarlier});
      const Cell defaults = run_one(sc, c, {0, 0, Setting::kDefaults});
      std::optional<Cell> best;
      std::string best_label;
      for (const Setting& s : grid_of(c)) {
        const Cell x = run_one(sc, c, s);
        if (x.finished && (!best || x.rms < best->rms)) best = x, best_label = label(c, s);
      }
      row += " " + text(earlier) + " / " + text(defaults) + " / " +
             (best ? text(*best) + " (" + best_label + ")" : std::string("none finishes")) + " |";
    }
    rows[i] = row;
  });
  for (const std::string& r : rows) std::printf("%s\n", r.c_str());
  std::printf("\n");
  for (std::size_t p = 0; p < peers.size(); ++p)
    std::printf("Chosen for %s: %s.\n", peers[p].c_str(), label(peers[p], chosen[p]).c_str());
  return 0;
}
