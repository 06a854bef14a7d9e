#include "tests/fuzz/cdr_sample.h"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/wire/receive_guard.h"

namespace law::fuzz {
namespace {

[[noreturn]] void Die(const char* what, const char* type) {
  std::fprintf(stderr, "cdr_sample: %s (%s)\n", what, type);
  std::abort();
}

dds_entity_t Participant() {
  static const dds_entity_t pp = [] {
    // Loopback only, no multicast, no peers: nothing leaves the host.
    setenv("CYCLONEDDS_URI", LAW_FUZZ_DDS_CONFIG, 1);
    const dds_entity_t p = dds_create_participant(201, nullptr, nullptr);
    if (p < 0) Die(dds_strretcode(p), "participant");
    std::atexit([] { dds_delete(DDS_CYCLONEDDS_HANDLE); });
    return p;
  }();
  return pp;
}

}  // namespace

// The topic's sertype (Cyclone 0.10 has no getter for it): the type of a
// serdata taken in serialized form from a reader of the topic after one local
// write of `example`. The topic, which stays, keeps the sertype alive.
CdrType::CdrType(const dds_topic_descriptor_t& desc, const void* example) : desc_(desc) {
  const dds_entity_t pp = Participant();
  std::string name = std::string("fuzz_") + desc.m_typename;
  for (char& c : name)
    if (c == ':') c = '_';
  const dds_entity_t t = dds_create_topic(pp, &desc, name.c_str(), nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  const dds_entity_t r = dds_create_reader(pp, t, q, nullptr), w = dds_create_writer(pp, t, q, nullptr);
  dds_delete_qos(q);
  if (t < 0 || r < 0 || w < 0 || dds_write(w, example) < 0) Die("topic", desc.m_typename);
  ddsi_serdata* sd = nullptr;
  dds_sample_info_t info;
  for (int i = 0; i < 300 && dds_takecdr(r, &sd, 1, &info, DDS_ANY_STATE) != 1; ++i) dds_sleepfor(DDS_MSECS(10));
  if (!sd) Die("no sample taken", desc.m_typename);
  type_ = sd->type;
  ddsi_serdata_unref(sd);
  // Received bytes pass the service's receive guard first, as a reader's do.
  if (!wire::GuardType(type_).ok()) Die("the receive guard refuses the type", desc.m_typename);
  dds_delete(r);
  dds_delete(w);
}

bool CdrType::FromCdr(std::string_view bytes, void* sample) const {
  std::memset(sample, 0, desc_.m_size);
  ddsrt_iovec_t iov{const_cast<char*>(bytes.data()), static_cast<ddsrt_iov_len_t>(bytes.size())};
  ddsi_serdata* sd = ddsi_serdata_from_ser_iov(type_, SDK_DATA, 1, &iov, bytes.size());
  if (!sd) return false;
  const bool ok = ddsi_serdata_to_sample(sd, sample, nullptr, nullptr);
  ddsi_serdata_unref(sd);
  if (!ok) Free(sample);
  return ok;
}

void CdrType::Free(void* sample) const {
  ddsi_sertype_free_sample(type_, sample, DDS_FREE_CONTENTS);
  std::memset(sample, 0, desc_.m_size);
}

std::string CdrType::ToCdr(const void* sample) const {
  ddsi_serdata* sd = ddsi_serdata_from_sample(type_, SDK_DATA, sample);
  std::string out(ddsi_serdata_size(sd), '\0');
  ddsi_serdata_to_ser(sd, 0, out.size(), out.data());
  ddsi_serdata_unref(sd);
  return out;
}

}  // namespace law::fuzz
