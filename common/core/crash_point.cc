#include "common/core/crash_point.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <string>
#include <thread>

namespace law::core {
namespace {

struct Plan {
  std::string name;  // empty: no crash planned
  long hit = 1;
  std::atomic<long> seen{0};
};

// LAW_CRASH_AT=name[:N] (hit N, default 1) or LAW_DELAY_AT=name:MS (hit = MS).
Plan* ReadPlan(const char* var) {
  auto* p = new Plan;
  if (const char* v = std::getenv(var); v && *v) {
    std::string s(v);
    if (auto colon = s.rfind(':'); colon != std::string::npos) {
      p->hit = std::max(1L, std::strtol(s.c_str() + colon + 1, nullptr, 10));
      s.resize(colon);
    }
    p->name = s;
  }
  return p;
}

Plan& GetPlan() {
  static Plan* plan = ReadPlan("LAW_CRASH_AT");
  return *plan;
}

}  // namespace

void CrashPoint(std::string_view name) {
  Plan& p = GetPlan();
  if (p.name.empty() || p.name != name) return;
  if (p.seen.fetch_add(1) + 1 == p.hit) std::raise(SIGKILL);
}

bool CrashPointArmed(std::string_view name) { return GetPlan().name == name; }

void DelayPoint(std::string_view name) {
  static Plan* plan = ReadPlan("LAW_DELAY_AT");
  if (plan->name.empty() || plan->name != name) return;
  std::this_thread::sleep_for(std::chrono::milliseconds(plan->hit));
}

static Plan& FailPlan() {
  static Plan* plan = ReadPlan("LAW_FAIL_AT");
  return *plan;
}

bool FailPoint(std::string_view name) {
  Plan& p = FailPlan();
  if (p.name.empty() || p.name != name) return false;
  return p.seen.fetch_add(1) < p.hit;
}

void ArmFailPoint(std::string_view name, long times) {
  Plan& p = FailPlan();
  p.name = name;
  p.hit = times;
  p.seen = 0;
}

}  // namespace law::core
