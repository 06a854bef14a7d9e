#include "learner/schedule.h"

#include <cmath>

namespace law::learner {

double DaggerSchedule::Beta(int iteration) const { return std::pow(c_.p, iteration); }

std::string DaggerSchedule::Supervision(int iteration) const {
  auto arrow = c_.supervision.find("->");
  if (arrow == std::string::npos) return c_.supervision;
  return iteration < c_.switch_iteration ? c_.supervision.substr(0, arrow) : c_.supervision.substr(arrow + 2);
}

}  // namespace law::learner
