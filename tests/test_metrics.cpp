// The run's figures against their definitions (scenario-format.md, summary
// fields): on signals whose statistics are known in closed form, and on a
// real run, recomputed here from its own trace.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hitchpilot/metrics/metrics.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

// e(t) = A sin(2 pi t / P), sampled every dt_s from 0 to duration_s inclusive.
struct Sampled {
  std::vector<double> t, e;
};
Sampled sine(double amplitude, double period_s, double duration_s, double dt_s) {
  Sampled s;
  const long n = std::lround(duration_s / dt_s);
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    s.t.push_back(t);
    s.e.push_back(amplitude * std::sin(2.0 * kPi * t / period_s));
  }
  return s;
}

}  // namespace

TEST(ErrorStats, ASineHasItsClosedFormStatistics) {
  // 60 s of a 0.3 m, 4 s sine sampled at 1 ms: rms A / sqrt(2), max A, and
  // over the last 20 s (five whole periods) a mean |e| of 2 A / pi; the run
  // ends on a zero crossing. The tolerances are the sampling's, O(dt / P).
  const double A = 0.3;
  const Sampled s = sine(A, 4.0, 60.0, 0.001);
  const ErrorStats st = error_stats(s.t, s.e);
  EXPECT_NEAR(st.rms, A / std::sqrt(2.0), 1e-4);
  EXPECT_NEAR(st.max_abs, A, 1e-6);
  EXPECT_NEAR(st.steady_state, 2.0 * A / kPi, 1e-4);
  EXPECT_NEAR(st.final_abs, 0.0, 1e-9);
}

TEST(ErrorStats, TheSteadyStateIsTheMeanOverTheLastTwentySecondsOnly) {
  // 0.5 m for 40 s, then 0.1 m for 15 s and 0.3 m for the last 5 s, every
  // 0.1 s: the steady state is the mean over the last 20 s (201 samples),
  // which neither a shorter window (0.3) nor a longer one (above 0.15)
  // gives; the rms and the maximum see all of it.
  std::vector<double> t, e;
  for (int k = 0; k <= 600; ++k) {
    t.push_back(0.1 * k);
    e.push_back(t.back() < 40.0 - 1e-9 ? 0.5 : (t.back() < 55.0 - 1e-9 ? -0.1 : 0.3));
  }
  const ErrorStats st = error_stats(t, e);
  EXPECT_NEAR(st.steady_state, (150 * 0.1 + 51 * 0.3) / 201.0, 1e-12);
  EXPECT_DOUBLE_EQ(st.max_abs, 0.5);
  EXPECT_DOUBLE_EQ(st.final_abs, 0.3);
  EXPECT_NEAR(st.rms, std::sqrt((400 * 0.25 + 150 * 0.01 + 51 * 0.09) / 601.0), 1e-12);
  // A run shorter than the window: the mean over all of it.
  const ErrorStats short_run = error_stats({0.0, 1.0, 2.0}, {0.1, -0.2, 0.6});
  EXPECT_NEAR(short_run.steady_state, 0.3, 1e-12);
  EXPECT_NEAR(short_run.rms, std::sqrt((0.01 + 0.04 + 0.36) / 3.0), 1e-12);
  const ErrorStats none = error_stats({}, {});
  EXPECT_EQ(none.rms, 0.0);
  EXPECT_EQ(none.steady_state, 0.0);
}

TEST(ErrorStats, TheSampleTwentySecondsBeforeTheEndCountsWhateverTheRounding) {
  // At the 20 ms period the run ends at 2399 * 0.02 = 47.980000000000004 s,
  // 20 s after sample 1399 (27.98 s) in exact arithmetic but not in doubles:
  // the window is samples 1399 to 2399, 1001 of them, and the one before
  // stays out.
  std::vector<double> t, e;
  for (int k = 0; k <= 2399; ++k) {
    t.push_back(k * 0.02);
    e.push_back(k == 1399 ? 1.0 : (k == 1398 ? 50.0 : 0.0));
  }
  ASSERT_GT(t.back() - 20.0, t[1399]);  // the rounding this test is about
  EXPECT_NEAR(error_stats(t, e).steady_state, 1.0 / 1001.0, 1e-15);
  // At a period whose times here carry no such rounding, the same window.
  t.clear(), e.clear();
  for (int k = 0; k <= 1500; ++k) {
    t.push_back(k * 0.1);
    e.push_back(k == 1300 ? 1.0 : (k == 1299 ? 50.0 : 0.0));
  }
  EXPECT_NEAR(error_stats(t, e).steady_state, 1.0 / 201.0, 1e-15);
}

TEST(Percentiles, MedianAndNearestRankP99) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // unsorted on purpose
  Percentiles p = percentiles(v);
  EXPECT_DOUBLE_EQ(p.median, 50.5);
  EXPECT_DOUBLE_EQ(p.p99, 99.0);  // rank ceil(0.99 * 100) = 99
  v.push_back(1000.0);            // 101 values: rank ceil(99.99) = 100
  p = percentiles(v);
  EXPECT_DOUBLE_EQ(p.median, 51.0);
  EXPECT_DOUBLE_EQ(p.p99, 100.0);
  p = percentiles({7.0});
  EXPECT_DOUBLE_EQ(p.median, 7.0);
  EXPECT_DOUBLE_EQ(p.p99, 7.0);
}

TEST(RunSummary, EveryFigureIsTheTracesOwn) {
  // The docking path with the paper's feed-forward alone (no anticipation):
  // its turn outruns the articulation and needs correction maneuvers, so
  // the count is not trivially zero.
  Scenario sc;
  sc.name = "docking";
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, 0.5 * kPi, 0}, {-19, -25, 0.5 * kPi, 0}}}};
  sc.duration_s = 150.0;
  sc.predictive.anticipation = 0.0;
  const RunResult run = run_scenario(sc);
  ASSERT_GT(run.trace.size(), 1000u);

  // Written out again from the spec's definitions, sample by sample.
  double lat_sq = 0.0, head_sq = 0.0, lat_max = 0.0, head_max = 0.0, lat_tail = 0.0, head_tail = 0.0;
  int tail_n = 0, corrections = 0;
  const double end_s = run.trace.back().t_s;
  bool in_correction = false;
  for (const TraceRow& r : run.trace) {
    lat_sq += r.lateral_error_m * r.lateral_error_m;
    head_sq += r.heading_error_rad * r.heading_error_rad;
    lat_max = std::max(lat_max, std::abs(r.lateral_error_m));
    head_max = std::max(head_max, std::abs(r.heading_error_rad));
    // The last 20 s at the 20 ms period: the last 1001 samples, counted
    // by index so that no rounding of the times enters the reference.
    if (&r - run.trace.data() >= static_cast<std::ptrdiff_t>(run.trace.size()) - 1001) {
      lat_tail += std::abs(r.lateral_error_m), head_tail += std::abs(r.heading_error_rad);
      ++tail_n;
    }
    // A maneuver started: a correction after any other driving mode. The
    // stop inside a maneuver (its gear changes) does not end it.
    if (r.mode == DrivingMode::kStopped) continue;
    const bool correcting = r.mode == DrivingMode::kCorrection;
    if (correcting && !in_correction) ++corrections;
    in_correction = correcting;
  }
  const double n = static_cast<double>(run.trace.size());
  const RunSummary& s = run.summary;
  EXPECT_GE(corrections, 1);
  EXPECT_EQ(s.corrections, corrections);
  EXPECT_NEAR(s.lateral_error.rms, std::sqrt(lat_sq / n), 1e-12);
  EXPECT_NEAR(s.heading_error.rms, std::sqrt(head_sq / n), 1e-12);
  EXPECT_DOUBLE_EQ(s.lateral_error.max_abs, lat_max);
  EXPECT_DOUBLE_EQ(s.heading_error.max_abs, head_max);
  EXPECT_DOUBLE_EQ(s.lateral_error.final_abs, std::abs(run.trace.back().lateral_error_m));
  EXPECT_DOUBLE_EQ(s.heading_error.final_abs, std::abs(run.trace.back().heading_error_rad));
  EXPECT_NEAR(s.lateral_error.steady_state, lat_tail / tail_n, 1e-12);
  EXPECT_NEAR(s.heading_error.steady_state, head_tail / tail_n, 1e-12);
  EXPECT_DOUBLE_EQ(s.sim_time_s, end_s);
  // The run is longer than the window.
  EXPECT_EQ(tail_n, 1001);
  EXPECT_LT(tail_n, static_cast<int>(run.trace.size()));
}
