// Statistics of a sweep's rows (docs/sweep.md, "aggregate.json").

#include <algorithm>
#include <cmath>

#include "hitchpilot/sweep/sweep.hpp"

namespace hitchpilot {

Quantiles quantiles(std::vector<double> v) {
  Quantiles q;
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least p % of the values at or below it.
  auto rank = [&](double p) {
    const auto n = static_cast<double>(v.size());
    const auto r = static_cast<std::size_t>(std::ceil(p / 100.0 * n));
    return v[std::clamp<std::size_t>(r, 1, v.size()) - 1];
  };
  q.p50 = rank(50.0);
  q.p90 = rank(90.0);
  q.p99 = rank(99.0);
  q.max = v.back();
  return q;
}

namespace {

WorstCase worst_case(const SweepRow& r) {
  return {r.index, r.controller, r.plant, failure_reason(r), r.lateral_error.max_abs, r.end_distance_m};
}

GroupAggregate summarise(const std::vector<const SweepRow*>& rows, const AggregateOptions& o) {
  GroupAggregate g;
  std::vector<double> lat_rms, lat_max, lat_final, end_dist, head_rms, head_final;
  std::vector<const SweepRow*> successes, failures;
  for (const SweepRow* r : rows) {
    ++g.runs;
    g.successes += r->success ? 1 : 0;
    g.jackknifes += r->jackknifed ? 1 : 0;
    g.reached_end += r->reached_end ? 1 : 0;
    ++g.end_reasons[r->end_reason];
    (r->success ? successes : failures).push_back(r);
    // A sample that could not be built never ran: its zeros would pull the
    // percentiles toward a perfect run.
    if (r->end_reason == "setup-error") continue;
    lat_rms.push_back(r->lateral_error.rms);
    lat_max.push_back(r->lateral_error.max_abs);
    lat_final.push_back(r->lateral_error.final_abs);
    end_dist.push_back(r->end_distance_m);
    head_rms.push_back(r->heading_error.rms);
    head_final.push_back(r->heading_error.final_abs);
  }
  // Worst first: a jackknife, then a run that never reached the end, then
  // one that stopped too far from it; within each, the larger error first.
  // A total order on the rows' values, so a shard's list holds every case
  // of the whole sweep's list that belongs to it (docs/sweep.md, merging).
  auto rank = [](const SweepRow* r) { return r->jackknifed ? 0 : !r->reached_end ? 1 : 2; };
  auto size = [&](const SweepRow* r) { return rank(r) == 2 ? r->end_distance_m : r->lateral_error.max_abs; };
  std::stable_sort(failures.begin(), failures.end(), [&](const SweepRow* a, const SweepRow* b) {
    if (rank(a) != rank(b)) return rank(a) < rank(b);
    return size(a) > size(b);
  });
  for (std::size_t i = 0; i < failures.size() && g.worst.size() < o.max_failures; ++i)
    g.worst.push_back(worst_case(*failures[i]));
  g.success_rate = g.runs ? static_cast<double>(g.successes) / static_cast<double>(g.runs) : 0.0;
  g.lateral_rms_m = quantiles(std::move(lat_rms));
  g.lateral_max_m = quantiles(std::move(lat_max));
  g.lateral_final_m = quantiles(std::move(lat_final));
  g.end_distance_m = quantiles(std::move(end_dist));
  g.heading_rms_rad = quantiles(std::move(head_rms));
  g.heading_final_rad = quantiles(std::move(head_final));
  if (g.worst.size() < o.min_listed) {
    // Stable on the rows' order, so ties are listed in index order.
    std::stable_sort(successes.begin(), successes.end(), [](const SweepRow* a, const SweepRow* b) {
      return a->lateral_error.max_abs > b->lateral_error.max_abs;
    });
    for (std::size_t i = 0; i < successes.size() && g.worst.size() < o.min_listed; ++i)
      g.worst.push_back(worst_case(*successes[i]));
  }
  return g;
}

}  // namespace

SweepAggregate aggregate(const std::vector<SweepRow>& rows, const AggregateOptions& options) {
  SweepAggregate out;
  std::vector<std::pair<std::string, std::string>> keys;
  std::vector<std::vector<const SweepRow*>> members;
  std::vector<const SweepRow*> all;
  for (const SweepRow& r : rows) {
    all.push_back(&r);
    const std::pair<std::string, std::string> key{r.controller, r.plant};
    auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      members.emplace_back();
      it = keys.end() - 1;
    }
    members[static_cast<std::size_t>(it - keys.begin())].push_back(&r);
  }
  out.overall = summarise(all, options);
  out.overall.worst.clear();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    GroupAggregate g = summarise(members[i], options);
    g.controller = keys[i].first;
    g.plant = keys[i].second;
    out.overall.worst.insert(out.overall.worst.end(), g.worst.begin(), g.worst.end());
    out.groups.push_back(std::move(g));
  }
  return out;
}

}  // namespace hitchpilot
