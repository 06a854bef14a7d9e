#include "learner/schedule.h"

#include <cmath>

namespace law::learner {

double DaggerSchedule::Beta(int iteration) const { return std::pow(c_.p, iteration); }

uint64_t DaggerSchedule::FirstDraw(int it) const {
  uint64_t n = 0;
  for (int i = 0; i < it; ++i) n += static_cast<uint64_t>(UpdateSize(i));
  return n;
}

std::string DaggerSchedule::Supervision(int iteration) const {
  auto arrow = c_.supervision.find("->");
  if (arrow == std::string::npos) return c_.supervision;
  return iteration < c_.switch_iteration ? c_.supervision.substr(0, arrow) : c_.supervision.substr(arrow + 2);
}

}  // namespace law::learner
