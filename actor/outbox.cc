#include "actor/outbox.h"

#include <algorithm>

namespace law::actor {

using core::Status;

void Outbox::Add(uint64_t seq, Entry e) {
  if (acked_.Has(seq)) return;
  if (auto it = entries_.find(seq); it != entries_.end()) bytes_ -= it->second.bytes.size();
  bytes_ += e.bytes.size();
  entries_[seq] = std::move(e);
}

size_t Outbox::OnAck(const store::DurableSeqs& durable) {
  const uint64_t watermark = std::max(acked_.watermark, durable.watermark);
  acked_ = durable;
  acked_.watermark = watermark;
  size_t dropped = 0;
  for (auto it = entries_.begin(); it != entries_.end();) {
    if (durable.Has(it->first)) {
      bytes_ -= it->second.bytes.size();
      it = entries_.erase(it);
      ++dropped;
    } else {
      ++it;
    }
  }
  return dropped;
}

Status Outbox::Send(uint64_t seq, uint64_t incarnation, TimePoint now, const SendFn& send) {
  auto it = entries_.find(seq);
  if (it == entries_.end()) return Status::InvalidArgument("outbox: seq {} is not in the box", seq);
  if (Blocked(now)) return Status::Ok();
  Status st = send(seq, it->second);
  if (st.code() == core::StatusCode::kUnavailable) {
    hold_.Block(now);
    return Status::Ok();
  }
  LAW_RETURN_IF_ERROR(st);
  it->second.sent = now;
  it->second.sent_to = incarnation;
  return Status::Ok();
}

Status Outbox::Resend(uint64_t incarnation, double resend_seconds, TimePoint now, const SendFn& send) {
  for (auto& [seq, e] : entries_) {
    if (Blocked(now)) break;
    if (e.sent_to != incarnation || std::chrono::duration<double>(now - e.sent).count() > resend_seconds)
      LAW_RETURN_IF_ERROR(Send(seq, incarnation, now, send));
  }
  return Status::Ok();
}

}  // namespace law::actor
