// A check Cyclone DDS runs for the service on receipt, before it deserialises.
//
// Cyclone validates a received sample while it normalises it (byte order, bounds)
// in its receive thread, before any reader sees it. In 0.10.x (Debian 12 ships
// 0.10.2) the bounds check of an 8-byte field in XCDR2 checks 4 bytes: a sample
// encoded XCDR2 whose uint64 or double fields run past its end makes the
// normaliser read and, for big-endian input, write past the heap buffer (4 bytes
// for a scalar, up to 4 bytes per element for a sequence). Fixed upstream in 11.0 (commit
// 9dd9e75, "Fix in cdrstream check_align for XCDR2"), not in 0.10.x. Found by
// tests/fuzz/ack_fuzz.cc (input tests/fuzz/corpus/ack/regress-xcdr2-be-overread).
//
// The service writes XCDR1 only, whose check is right (an 8-byte field is
// aligned to, and checked for, 8 bytes). GuardReceipt makes every reader in
// this process refuse a sample in any other encoding before Cyclone normalises
// it: the receive functions (from_ser, from_ser_iov) of Cyclone's XCDR1 serdata
// table are replaced, in place, by ones that look at the 4-byte encapsulation
// header first (CheckDeserialisable), count what they refuse per type, and
// call Cyclone's. Cyclone 0.10 has no getter for a topic's type: it is read
// from a short-lived reader of the topic made with a reader history cache
// that records it.
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <string>

#include "common/core/status.h"

struct ddsi_sertype;

namespace law::wire {

// Guards `topic`'s type (idempotent) and returns its count of samples refused
// on receipt, process-wide, for as long as the process lives. `qos`: the
// reader's (the probe reads where it will: with DDS Security, a partition its
// permissions grant); `name` for errors.
core::Result<const std::atomic<uint64_t>*> GuardReceipt(dds_entity_t participant, dds_entity_t topic,
                                                        const dds_qos_t* qos, const std::string& name);

// The same, for a type already in hand (the fuzz targets'): an error if it is
// not a type of dds_create_topic.
core::Result<const std::atomic<uint64_t>*> GuardType(const ddsi_sertype* type);

// `topic`'s type, as its readers receive with it (read by the probe).
core::Result<const ddsi_sertype*> TopicType(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                                            const std::string& name);

}  // namespace law::wire
