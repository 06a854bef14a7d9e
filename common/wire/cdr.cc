#include "common/wire/cdr.h"

#include <algorithm>
#include <bit>
#include <cstring>

namespace law::wire {

using core::Result;
using core::Status;

namespace {

template <class U>
U ByteSwap(U x) {
  if constexpr (sizeof(U) == 8)
    return __builtin_bswap64(x);
  else if constexpr (sizeof(U) == 4)
    return __builtin_bswap32(x);
  else
    return x;
}

// Reads CDR primitives at their alignment (relative to the end of the header).
class CdrReader {
 public:
  CdrReader(std::string_view body, bool swap, size_t max_align) : body_(body), swap_(swap), max_align_(max_align) {}
  template <class U>
  bool Get(U* out) {
    const size_t align = std::min(sizeof(U), max_align_);
    pos_ = (pos_ + align - 1) / align * align;
    if (pos_ > body_.size() || body_.size() - pos_ < sizeof(U)) return false;
    std::memcpy(out, body_.data() + pos_, sizeof(U));
    if (swap_) *out = ByteSwap(*out);
    pos_ += sizeof(U);
    return true;
  }
  bool Bytes(uint32_t n, std::string_view* out) {
    if (pos_ > body_.size() || body_.size() - pos_ < n) return false;
    *out = body_.substr(pos_, n);
    pos_ += n;
    return true;
  }

 private:
  std::string_view body_;
  bool swap_;
  size_t max_align_;
  size_t pos_ = 0;
};

}  // namespace

Result<TrajectoryView> ParseTrajectoryCdr(std::string_view cdr) {
  if (cdr.size() < 4) return Status::Corruption("trajectory sample: {} bytes, no encapsulation header", cdr.size());
  // Encapsulation identifier (big-endian on the wire): 0/1 CDR BE/LE (XCDR1),
  // 6/7 PLAIN_CDR2 BE/LE (XCDR2; a @final struct has no DHEADER).
  const unsigned id = static_cast<unsigned char>(cdr[0]) << 8 | static_cast<unsigned char>(cdr[1]);
  if (id != 0 && id != 1 && id != 6 && id != 7)
    return Status::Corruption("trajectory sample: encapsulation {:#06x} is not CDR or plain CDR2", id);
  const bool little = id & 1;
  CdrReader r(cdr.substr(4), little != (std::endian::native == std::endian::little), id >= 6 ? 4 : 8);
  TrajectoryView v;
  uint32_t length = 0;
  if (!r.Get(&v.actor_id) || !r.Get(&v.run_id) || !r.Get(&v.seq) || !r.Get(&v.policy_version) || !r.Get(&v.iteration) ||
      !r.Get(&length))
    return Status::Corruption("trajectory sample: {} bytes end inside the fixed fields", cdr.size());
  if (!r.Bytes(length, &v.record))
    return Status::Corruption("trajectory sample: record of {} bytes in a sample of {}", length, cdr.size());
  return v;
}

Status CheckDeserialisable(std::string_view cdr, std::string_view what) {
  if (cdr.size() < 4) return Status::Corruption("{} sample: {} bytes, no encapsulation header", what, cdr.size());
  const unsigned id = static_cast<unsigned char>(cdr[0]) << 8 | static_cast<unsigned char>(cdr[1]);
  if (id != 0 && id != 1)
    return Status::Corruption(
        "{} sample: encapsulation {:#06x} is not XCDR1 (0x0000 or 0x0001, what the service writes)", what, id);
  return Status::Ok();
}

}  // namespace law::wire
