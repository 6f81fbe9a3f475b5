#include "hitchpilot/core/ipopt_lock.hpp"

namespace hitchpilot {

std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace hitchpilot
