#include "ipopt_lock.hpp"

namespace hitchpilot::detail {

std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace hitchpilot::detail
