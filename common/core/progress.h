// Progress reporting for long-running commands: rate and ETA on stderr. On a
// terminal a line every 0.5 s; into a log (stderr not a terminal) a line every
// 10 s or every 10% of the total, whichever comes first, so a log stays
// readable (LAW_PROGRESS_SECONDS overrides the period).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace law::core {

class Progress {
 public:
  // `total` = 0 means unknown (no ETA). `unit` names what is counted ("steps").
  Progress(std::string label, uint64_t total, std::string unit);
  // Adds `n` finished items; prints when at least `interval` passed since the last line.
  void Add(uint64_t n = 1);
  // Prints the final line (count, elapsed, mean rate).
  void Finish();
  double Rate() const;  // items per second so far
  uint64_t done() const { return done_; }

 private:
  void Print(bool final_line);
  std::string label_;
  std::string unit_;
  uint64_t total_;
  uint64_t done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
  bool finished_ = false;
  std::chrono::milliseconds period_;
  uint64_t next_tenth_ = 0;  // log mode: the count at which the next 10% line is due
};

}  // namespace law::core
