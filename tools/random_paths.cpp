// Prints docs/sweep.md's figures on the random path generator: the tightest
// radius it allows for the paper's tractor with three trailers, and the
// curvature drafts the paths of a sweep spec took. Run: scripts/random_paths.sh.

#include <algorithm>
#include <cstdio>
#include <exception>
#include <vector>

#include "hitchpilot/io/sweep_io.hpp"
#include "hitchpilot/sweep/sweep.hpp"

using namespace hitchpilot;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: random_paths SWEEP_SPEC.json (one with random paths)\n");
    return 2;
  }
  try {
    const io::SweepInput in = io::load_sweep_spec(argv[1]);
    const SweepSpec& spec = in.spec;
    if (!spec.scenarios.empty()) {
      std::fprintf(stderr, "%s: draws no random paths (it has base scenarios)\n", argv[1]);
      return 2;
    }
    std::printf("Tightest radius of the trailer axle's path, forward / backward (the paper's tractor: L1 %.2f m, "
                "max steer %.2f rad, hitch %.2f m; the spec's articulation fractions %.2f / %.2f):\n\n",
                VehicleGeometry{}.tractor_wheelbase_m, VehicleGeometry{}.max_steer_rad, VehicleGeometry{}.hitch_offset_m,
                spec.random_paths.forward_articulation_fraction, spec.random_paths.backward_articulation_fraction);
    std::printf("| trailer wheelbase | forward | backward |\n|---|---|---|\n");
    for (const double l2 : {3.0, 6.3, 14.0}) {
      VehicleGeometry g;
      g.trailer_wheelbase_m = l2;
      const PathCurvatureBound b = path_curvature_bound(g, spec.random_paths);
      std::printf("| %.1f m | %.1f m | %.1f m |\n", l2, 1.0 / b.forward_per_m, 1.0 / b.backward_per_m);
    }
    // The sweep's own samples: its geometries and its path draws.
    std::vector<int> attempts;
    for (std::size_t i = 0; i < static_cast<std::size_t>(spec.runs); ++i)
      attempts.push_back(make_sample(spec, i).path_attempts);
    std::sort(attempts.begin(), attempts.end());
    const auto n = attempts.size();
    const long first_try = std::count(attempts.begin(), attempts.end(), 1);
    std::printf("\nCurvature drafts per path over the %zu samples of \"%s\": median %d, max %d; %ld accepted "
                "at the first draft%s.\n",
                n, spec.name.c_str(), attempts[n / 2], attempts.back(), first_try,
                attempts.back() > 64 ? "; some fell back to straight segments" : "");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
