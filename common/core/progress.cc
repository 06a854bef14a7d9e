#include "common/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace law::core {

Progress::Progress(std::string label, uint64_t total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {
  static const bool tty = isatty(STDERR_FILENO);
  static const char* env = std::getenv("LAW_PROGRESS_SECONDS");
  period_ = std::chrono::milliseconds(env ? static_cast<long>(1000 * std::atof(env)) : tty ? 500 : 10000);
  next_tenth_ = tty || total_ == 0 ? UINT64_MAX : (total_ + 9) / 10;
}

void Progress::Add(uint64_t n) {
  done_ += n;
  auto now = std::chrono::steady_clock::now();
  const bool tenth = done_ >= next_tenth_;
  if (now - last_print_ >= period_ || tenth) {
    last_print_ = now;
    if (tenth)
      while (next_tenth_ <= done_) next_tenth_ += (total_ + 9) / 10;
    Print(false);
  }
}

double Progress::Rate() const {
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return secs > 0 ? done_ / secs : 0.0;
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  Print(true);
}

void Progress::Print(bool final_line) {
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double rate = secs > 0 ? done_ / secs : 0.0;
  std::string line;
  if (total_ > 0) {
    double pct = 100.0 * static_cast<double>(done_) / static_cast<double>(total_);
    double eta = rate > 0 ? (total_ - std::min(done_, total_)) / rate : 0.0;
    line = fmt::format("{}: {}/{} {} ({:.1f}%) {:.1f} {}/s, elapsed {:.1f} s", label_, done_, total_, unit_, pct, rate,
                       unit_, secs);
    if (!final_line) line += fmt::format(", ETA {:.1f} s", eta);
  } else {
    line = fmt::format("{}: {} {} {:.1f} {}/s, elapsed {:.1f} s", label_, done_, unit_, rate, unit_, secs);
  }
  std::fprintf(stderr, "%s\n", line.c_str());
}

}  // namespace law::core
