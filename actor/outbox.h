// An actor's finished trajectories until the learner acks them as durable: the
// actor's half of exactly-once delivery. Each entry is sent once, and again
// when resend_seconds pass without an ack or a new learner incarnation
// appears (a restarted learner has not seen it); an ack (watermark + above)
// drops every entry it covers. Its bytes bound collection: the actor stops
// starting episodes while the outbox (and its sender's queue) hold more than
// service.outbox_bytes.
// After a write times out (a reader that does not keep up), nothing more is
// written for a second (Blocked), and the entries wait in the box.
//
// Thread safety: none; one actor thread owns it (the sending thread's entries
// reach it through that thread). No DDS: the writer is given.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/core/clock.h"
#include "common/core/status.h"
#include "common/store/durable_seqs.h"

namespace law::actor {

using TimePoint = core::SteadyClock::time_point;

// The hold after a timed-out write: nothing more is written for a second. The
// outbox keeps one; so does the sending thread, for its first writes.
class WriteHold {
 public:
  void Block(TimePoint now) {
    blocked_ = true;
    blocked_at_ = now;
  }
  bool Blocked(TimePoint now) const { return blocked_ && now - blocked_at_ < std::chrono::seconds(1); }

 private:
  bool blocked_ = false;
  TimePoint blocked_at_{};
};

class Outbox {
 public:
  struct Entry {
    std::string bytes;
    uint32_t iteration = 0;
    uint64_t policy_version = 0;
    TimePoint sent{};
    uint64_t sent_to = 0;  // learner incarnation it was last sent to (0: never sent)
  };
  // Writes one entry (the DDS writer). Unavailable = the write timed out.
  using SendFn = std::function<core::Status(uint64_t seq, const Entry& e)>;

  // Keeps `e` until acked; an entry the last ack already covers (it was acked
  // while it came from the sending thread) is dropped instead.
  void Add(uint64_t seq, Entry e);
  // The learner holds `durable`: drops those entries. Returns how many were dropped.
  size_t OnAck(const store::DurableSeqs& durable);

  // Sends `seq` (which must be in the box) to learner `incarnation` at `now`,
  // unless the wire is blocked; a timeout blocks it for a second.
  core::Status Send(uint64_t seq, uint64_t incarnation, TimePoint now, const SendFn& send);
  // Sends every entry not yet sent to `incarnation`, or sent more than
  // `resend_seconds` before `now`, in seq order, until the wire blocks.
  core::Status Resend(uint64_t incarnation, double resend_seconds, TimePoint now, const SendFn& send);

  // A write timed out at `now` (on the sending thread): nothing is written for a second.
  void Block(TimePoint now) { hold_.Block(now); }
  bool Blocked(TimePoint now) const { return hold_.Blocked(now); }
  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }
  uint64_t bytes() const { return bytes_; }
  bool Has(uint64_t seq) const { return entries_.count(seq) > 0; }

 private:
  std::map<uint64_t, Entry> entries_;
  uint64_t bytes_ = 0;
  store::DurableSeqs acked_;  // the last ack's, its watermark the highest yet acked
  WriteHold hold_;
};

}  // namespace law::actor
