// The regeneration tools' parallel loop: every job index run once, on all
// cores. Jobs write their own result slots, so the tables they print do not
// depend on which thread ran which job.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace hitchpilot::tools {

template <class Job>
void for_each_job(std::size_t count, const Job& job) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t j; (j = next++) < count;) job(j);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < std::max(1u, std::thread::hardware_concurrency()); ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
}

}  // namespace hitchpilot::tools
