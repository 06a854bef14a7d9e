#include "actor/sender.h"

#include "common/core/crash_point.h"

namespace law::actor {

using core::Status;

namespace {
uint64_t RawBytes(const store::TrajectoryRecord& r) {
  uint64_t n = 0;
  for (const auto& s : r.steps) n += s.depth.size() * sizeof(s.depth[0]) + s.rgb.size();
  return n;
}
}  // namespace

Sender::Sender(WriteFn write) : write_(std::move(write)), thread_([this] { Loop(); }) {}

Sender::~Sender() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void Sender::Submit(store::TrajectoryRecord r, uint64_t run_id, uint64_t incarnation) {
  const uint64_t bytes = RawBytes(r);
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(Job{std::move(r), run_id, incarnation, bytes});
    queued_bytes_ += bytes;
  }
  cv_.notify_one();
}

Status Sender::Take(std::vector<Done>* done) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& d : done_) done->push_back(std::move(d));
  done_.clear();
  return error_;
}

bool Sender::idle() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.empty() && !busy_ && done_.empty();
}

uint64_t Sender::queued_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queued_bytes_;
}

void Sender::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    Job job = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= job.bytes;
    busy_ = true;
    const bool write = error_.ok() && !hold_.Blocked(core::SteadyClock::now());
    lock.unlock();

    Done d;
    d.seq = job.record.seq;
    Status st;
    // The thread's boundary: what it throws (out of memory, say) becomes the
    // sender's error, which the actor's main thread returns; never std::terminate.
    try {
      d.entry.bytes = store::EncodeTrajectory(job.record);
      d.entry.iteration = static_cast<uint32_t>(job.record.dagger_iteration);
      d.entry.policy_version = job.record.policy_version;
      job.record = {};  // the raw record's memory goes before the next one's
      st = write ? write_(job.run_id, d.seq, d.entry) : Status::Ok();
    } catch (const std::exception& e) {
      st = Status::Internal("the sending thread: {}", e.what());
    }
    const auto now = core::SteadyClock::now();
    d.blocked = st.code() == core::StatusCode::kUnavailable;
    if (write && st.ok()) {
      d.entry.sent = now;
      d.entry.sent_to = job.incarnation;
      core::CrashPoint("actor.sent");
    }

    lock.lock();
    if (d.blocked) {
      hold_.Block(now);
    } else if (!st.ok() && error_.ok()) {
      error_ = st.WithContext(fmt::format("trajectory seq {}", d.seq));
    }
    done_.push_back(std::move(d));
    busy_ = false;
  }
}

}  // namespace law::actor
