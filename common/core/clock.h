// Time as logs, metrics and timeouts use it: seconds, as doubles.
#pragma once

#include <chrono>

namespace law::core {

using SteadyClock = std::chrono::steady_clock;
using SteadyClockTimePoint = SteadyClock::time_point;

// Seconds elapsed since `t` on the steady clock (timeouts, rates).
inline double SecondsSince(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

// Unix time in seconds, fractional (the "t" of metrics and log lines).
inline double UnixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace law::core
