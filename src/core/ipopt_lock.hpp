#pragma once
// Private to the library. IPOPT 3.11 with Debian's sequential MUMPS keeps
// state that is not safe to touch from two threads at once: two concurrent
// solves abort the process ("PB allocation in DMUMPS_LOAD_INIT", seen with
// two sweep threads planning at once). Every IPOPT application the library
// creates, solves with or destroys does so holding this lock.

#include <mutex>

namespace hitchpilot::detail {

std::mutex& ipopt_mutex();

}  // namespace hitchpilot::detail
