#include "common/core/crash_point.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <string>

namespace law::core {
namespace {

struct Plan {
  std::string name;  // empty: no crash planned
  long hit = 1;
  std::atomic<long> seen{0};
};

Plan& GetPlan() {
  static Plan* plan = [] {
    auto* p = new Plan;
    if (const char* v = std::getenv("LAW_CRASH_AT"); v && *v) {
      std::string s(v);
      if (auto colon = s.rfind(':'); colon != std::string::npos) {
        p->hit = std::max(1L, std::strtol(s.c_str() + colon + 1, nullptr, 10));
        s.resize(colon);
      }
      p->name = s;
    }
    return p;
  }();
  return *plan;
}

}  // namespace

void CrashPoint(std::string_view name) {
  Plan& p = GetPlan();
  if (p.name.empty() || p.name != name) return;
  if (p.seen.fetch_add(1) + 1 == p.hit) std::raise(SIGKILL);
}

bool CrashPointArmed(std::string_view name) { return GetPlan().name == name; }

}  // namespace law::core
