#pragma once
// IPOPT 3.11 with Debian's sequential MUMPS keeps state that is not safe to
// touch from two threads at once: two concurrent solves abort the process
// ("PB allocation in DMUMPS_LOAD_INIT", seen with two sweep threads planning
// at once). Every IPOPT application the library creates, solves with or
// destroys does so holding this one lock: lombard2026's articulation plans
// (at construction and at reset()) and every call of the NMPC peer.
//
// A program that also runs IPOPT itself, in another thread (its own
// planner, say), takes the same lock around its own IPOPT work:
//   const std::lock_guard<std::mutex> lock(hitchpilot::ipopt_mutex());

#include <mutex>

namespace hitchpilot {

/// The process-wide lock around every IPOPT call of the library.
std::mutex& ipopt_mutex();

}  // namespace hitchpilot
