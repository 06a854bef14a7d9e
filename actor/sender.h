// The collecting actor's sending thread: each finished trajectory is encoded
// and written to the learner here, so that the stepping threads go on while its
// ~1 MB is serialised and handed to DDS (on the driving thread it held the pool
// up for every finished episode). What it has written, or could not write
// because the wire was blocked, comes back to the owner's thread through Take(),
// which puts it into the Outbox: the Outbox still owns every entry until its
// ack, and resends from the owner's thread as before.
//
// Thread safety: Submit, Take, idle and queued_bytes from the owner's thread;
// the write function runs on the sending thread (Cyclone's dds_write is
// thread-safe; it must not touch the owner's state).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "actor/outbox.h"
#include "common/store/trajectory.h"

namespace law::actor {

class Sender {
 public:
  // Writes `e` as trajectory `seq` of run `run_id` (Unavailable: the write timed out).
  using WriteFn = std::function<core::Status(uint64_t run_id, uint64_t seq, const Outbox::Entry& e)>;
  struct Done {
    uint64_t seq = 0;
    Outbox::Entry entry;   // sent_to = 0: not written (the wire was blocked)
    bool blocked = false;  // this write timed out: the owner blocks its outbox
  };

  explicit Sender(WriteFn write);
  ~Sender();  // what is still queued is dropped (unacked: the actor's restart collects it again)
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  // Queues `r` for learner `incarnation` of run `run_id`.
  void Submit(store::TrajectoryRecord r, uint64_t run_id, uint64_t incarnation);
  // The entries handled since the last call, in submission order; the first
  // write error (not a timeout), if any, and then nothing more is written.
  core::Status Take(std::vector<Done>* done);
  // Nothing queued, being written or waiting to be taken.
  bool idle() const;
  // The raw bytes of the records queued and not yet encoded (for back-pressure).
  uint64_t queued_bytes() const;

 private:
  struct Job {
    store::TrajectoryRecord record;
    uint64_t run_id = 0, incarnation = 0, bytes = 0;
  };
  void Loop();

  WriteFn write_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> queue_;
  std::vector<Done> done_;
  core::Status error_;
  uint64_t queued_bytes_ = 0;
  bool busy_ = false, stop_ = false;
  WriteHold hold_;
  std::thread thread_;  // last: starts after the members it uses
};

}  // namespace law::actor
