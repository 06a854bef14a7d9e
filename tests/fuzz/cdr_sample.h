// A status or result sample from the bytes a peer sends, through Cyclone DDS's
// own code: the serialized form (encapsulation header + CDR) becomes a serdata
// as a reader's receive path makes it (normalised: malformed CDR is refused
// there), then the sample a reader's take would hand the learner. For the fuzz
// targets (tests/fuzz/*_fuzz.cc) and their seeds. All types share one
// participant, on loopback, with no peers.
#pragma once

#include <dds/dds.h>

#include <string>
#include <string_view>

struct ddsi_sertype;

namespace law::fuzz {

class CdrType {
 public:
  // `example`: any valid sample of the type (written once, locally, to learn
  // the topic's sertype).
  CdrType(const dds_topic_descriptor_t& desc, const void* example);
  // Deserialises `bytes` into *sample (zeroed first), as a service reader
  // receives them (wire::GuardReceipt: XCDR1 only; then Cyclone's
  // normaliser and deserialiser); false when either refuses them. A true result must be freed with Free.
  bool FromCdr(std::string_view bytes, void* sample) const;
  void Free(void* sample) const;
  // The serialized form of `sample` (as Cyclone writes it).
  std::string ToCdr(const void* sample) const;

 private:
  const dds_topic_descriptor_t& desc_;
  const ddsi_sertype* type_;
};

}  // namespace law::fuzz
