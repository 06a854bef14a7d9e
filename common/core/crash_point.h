// Fault injection for crash tests (as leveldb's tests crash at chosen points):
// code calls CrashPoint("name") where a crash matters, and a test sets
// LAW_CRASH_AT=name (or name:N for the N-th time it is reached, 1-based) to have
// the process SIGKILL itself there. Without the variable it is one relaxed load.
#pragma once

#include <string_view>

namespace law::core {

void CrashPoint(std::string_view name);
// Whether LAW_CRASH_AT names this point (for code that must make the crash's
// state visible first, e.g. write out what it buffered).
bool CrashPointArmed(std::string_view name);

// Slowness for fault tests: LAW_DELAY_AT=name:MS makes every DelayPoint("name")
// sleep MS milliseconds (a slow but live process). Without it, one relaxed load.
void DelayPoint(std::string_view name);

// Failures for fault tests: LAW_FAIL_AT=name:N makes the first N calls of
// FailPoint("name") return true (the caller then fails as if the operation
// had, e.g. a checkpoint write). Without it, one relaxed load and false.
bool FailPoint(std::string_view name);
// For unit tests: as if LAW_FAIL_AT=name:times were set (replaces any plan).
void ArmFailPoint(std::string_view name, long times);

}  // namespace law::core
