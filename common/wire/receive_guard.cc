#include "common/wire/receive_guard.h"

#include <dds/ddsc/dds_rhc.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_serdata_default.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <dds/ddsi/q_radmin.h>
#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "common/wire/cdr.h"
#include "common/wire/dds.h"

namespace law::wire {

using core::Result;
using core::Status;

namespace {

// Refusals per type name (the service has seven types; a process never
// forgets a type, so the counters live as long as it does).
struct Counter {
  std::atomic<const char*> type_name{nullptr};
  std::atomic<uint64_t> refused{0};
};
std::array<Counter, 32> counters;
// Taken by GuardType: counters are added, and tables patched, one at a time.
std::mutex guard_mu;

std::atomic<uint64_t>* CounterOf(const char* type_name) {
  for (auto& c : counters) {
    const char* n = c.type_name.load(std::memory_order_acquire);
    if (n == nullptr) break;
    if (std::strcmp(n, type_name) == 0) return &c.refused;
  }
  return nullptr;
}

std::atomic<uint64_t>* AddCounter(const char* type_name) {  // under guard_mu
  if (auto* c = CounterOf(type_name)) return c;
  for (auto& c : counters)
    if (c.type_name.load(std::memory_order_relaxed) == nullptr) {
      c.type_name.store(strdup(type_name), std::memory_order_release);  // kept for the process's life
      return &c.refused;
    }
  return nullptr;
}

ddsi_serdata* Refuse(const ddsi_sertype* type) {
  if (auto* c = CounterOf(type->type_name)) c->fetch_add(1, std::memory_order_relaxed);
  return nullptr;
}

bool Xcdr1(const unsigned char* header) {
  return CheckDeserialisable({reinterpret_cast<const char*>(header), 4}, "").ok();
}

// A table of serdata functions (Cyclone's, of XCDR1 keyed or keyless types)
// whose receive functions are guarded, with the originals they call.
struct Patched {
  std::atomic<const ddsi_serdata_ops*> table{nullptr};
  ddsi_serdata_from_ser_t from_ser = nullptr;
  ddsi_serdata_from_ser_iov_t from_ser_iov = nullptr;
};
std::array<Patched, 4> patched;

const Patched& Of(const ddsi_sertype* type) {
  for (const auto& p : patched)
    if (p.table.load(std::memory_order_acquire) == type->serdata_ops) return p;
  std::abort();  // a guarded function is called only through a patched table
}

ddsi_serdata* GuardedFromSer(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* frag, size_t size) {
  // The header is in the first fragment (Cyclone asserts it; not trusted here).
  if (size < 4 || frag == nullptr || frag->min != 0 || frag->maxp1 < 4 ||
      !Xcdr1(NN_RMSG_PAYLOADOFF(frag->rmsg, NN_RDATA_PAYLOAD_OFF(frag))))
    return Refuse(type);
  return Of(type).from_ser(type, kind, frag, size);
}

ddsi_serdata* GuardedFromSerIov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                                const ddsrt_iovec_t* iov, size_t size) {
  unsigned char header[4];
  size_t got = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && got < 4; ++i) {
    const size_t n = std::min<size_t>(4 - got, iov[i].iov_len);
    std::memcpy(header + got, iov[i].iov_base, n);
    got += n;
  }
  if (size < 4 || got < 4 || !Xcdr1(header)) return Refuse(type);
  return Of(type).from_ser_iov(type, kind, niov, iov, size);
}

// Guards the table in place: the same table, so every pointer comparison
// Cyclone makes of serdata and types (instance matching, the sertype registry,
// keyed or not, a writer's derived type) holds as before. The table is in
// libddsc's relocation-read-only data: made writable for the two stores.
Status Patch(const ddsi_serdata_ops* table) {  // under guard_mu
  for (const auto& p : patched)
    if (p.table.load(std::memory_order_acquire) == table) return Status::Ok();
  if (table->from_ser == GuardedFromSer) return Status::Ok();
  Patched* slot = nullptr;
  for (auto& p : patched)
    if (p.table.load(std::memory_order_relaxed) == nullptr) {
      slot = &p;
      break;
    }
  if (slot == nullptr) return Status::Internal("receive guard: more than {} serdata tables", patched.size());
  slot->from_ser = table->from_ser;
  slot->from_ser_iov = table->from_ser_iov;
  slot->table.store(table, std::memory_order_release);  // before the table calls the guards
  const uintptr_t page = static_cast<uintptr_t>(sysconf(_SC_PAGESIZE));
  const uintptr_t lo = reinterpret_cast<uintptr_t>(table) & ~(page - 1);
  const uintptr_t hi = (reinterpret_cast<uintptr_t>(table + 1) + page - 1) & ~(page - 1);
  void* start = reinterpret_cast<void*>(lo);
  if (mprotect(start, hi - lo, PROT_READ | PROT_WRITE) != 0)
    return Status::Internal("receive guard: mprotect of Cyclone's serdata table: {}", std::strerror(errno));
  auto* t = const_cast<ddsi_serdata_ops*>(table);
  __atomic_store_n(&t->from_ser, &GuardedFromSer, __ATOMIC_RELEASE);
  __atomic_store_n(&t->from_ser_iov, &GuardedFromSerIov, __ATOMIC_RELEASE);
  mprotect(start, hi - lo, PROT_READ);
  return Status::Ok();
}

// A reader history cache that keeps nothing and records the reader's type
// (what Cyclone hands it in associate): the probe GuardReceipt reads it with.
struct ProbeRhc {
  dds_rhc rhc;
  const ddsi_sertype** type;
};
bool ProbeStore(ddsi_rhc*, const ddsi_writer_info*, ddsi_serdata*, ddsi_tkmap_instance*) { return true; }
void ProbeUnregister(ddsi_rhc*, const ddsi_writer_info*) {}
void ProbeRelinquish(ddsi_rhc*, const uint64_t) {}
void ProbeSetQos(ddsi_rhc*, const dds_qos*) {}
void ProbeFree(ddsi_rhc* r) { delete reinterpret_cast<ProbeRhc*>(r); }
int32_t ProbeReadTake(dds_rhc*, bool, void**, dds_sample_info_t*, uint32_t, uint32_t, dds_instance_handle_t,
                      dds_readcond*) {
  return 0;
}
int32_t ProbeReadTakeCdr(dds_rhc*, bool, ddsi_serdata**, dds_sample_info_t*, uint32_t, uint32_t, uint32_t, uint32_t,
                         dds_instance_handle_t) {
  return 0;
}
bool ProbeAddCondition(dds_rhc*, dds_readcond*) { return true; }
void ProbeRemoveCondition(dds_rhc*, dds_readcond*) {}
uint32_t ProbeLock(dds_rhc*) { return 0; }
dds_return_t ProbeAssociate(dds_rhc* r, dds_reader*, const ddsi_sertype* type, ddsi_tkmap*) {
  *reinterpret_cast<ProbeRhc*>(r)->type = type;
  return DDS_RETCODE_OK;
}
const dds_rhc_ops kProbeOps = {
    {ProbeStore, ProbeUnregister, ProbeRelinquish, ProbeSetQos, ProbeFree},
    ProbeReadTake,
    ProbeReadTake,
    ProbeReadTakeCdr,
    ProbeReadTakeCdr,
    ProbeAddCondition,
    ProbeRemoveCondition,
    ProbeLock,
    ProbeAssociate,
};

}  // namespace

Result<const std::atomic<uint64_t>*> GuardType(const ddsi_sertype* type) {
  std::lock_guard lock(guard_mu);
  if (type->ops != &ddsi_sertype_ops_default)
    return Status::Internal("type {}: not a type of dds_create_topic (no receive guard)", type->type_name);
  auto* counter = AddCounter(type->type_name);
  if (counter == nullptr) return Status::Internal("receive guard: more than {} types", counters.size());
  LAW_RETURN_IF_ERROR(Patch(type->serdata_ops));
  return counter;
}

Result<const ddsi_sertype*> TopicType(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                                      const std::string& name) {
  const ddsi_sertype* type = nullptr;
  auto* probe = new ProbeRhc{{}, &type};
  probe->rhc.common.ops = &kProbeOps;
  // The reader owns the cache from here (freed through ProbeFree).
  const dds_entity_t r = dds_create_reader_rhc(participant, topic, qos, nullptr, &probe->rhc);
  if (r < 0) {
    delete probe;
    return DdsError(r, "create reader " + name + " (the receive guard's probe of its type)");
  }
  dds_delete(r);  // the topic, which stays, keeps the type alive
  if (type == nullptr) return Status::Internal("{}: the type probe did not see the topic's type", name);
  return type;
}

Result<const std::atomic<uint64_t>*> GuardReceipt(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                                                  const std::string& name) {
  LAW_ASSIGN_OR_RETURN(const ddsi_sertype* type, TopicType(participant, topic, qos, name));
  auto counter = GuardType(type);
  if (!counter.ok()) return Status::Internal("{}: {}", name, counter.status().message());
  return *counter;
}

}  // namespace law::wire
