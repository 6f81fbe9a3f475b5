#pragma once
// The library's own spelling of the public lock (hitchpilot/core/ipopt_lock.hpp).

#include "hitchpilot/core/ipopt_lock.hpp"

namespace hitchpilot::detail {

using hitchpilot::ipopt_mutex;

}  // namespace hitchpilot::detail
