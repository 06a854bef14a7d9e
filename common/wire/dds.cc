#include "common/wire/dds.h"

#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <cstring>

#include "common/core/text.h"
#include "default_config.h"

namespace law::wire {

using core::Result;
using core::Status;

Status DdsError(dds_return_t rc, const std::string& what) {
  return Status::Internal("DDS {}: {} ({})", what, dds_strretcode(rc), rc);
}

const char* TopicSuffix(Topic t) {
  switch (t) {
    case Topic::kTrajectories:
      return "trajectories";
    case Topic::kAcks:
      return "acks";
    case Topic::kWeights:
      return "weights";
    case Topic::kControl:
      return "control";
    case Topic::kActorStatus:
      return "actor_status";
    case Topic::kLearnerStatus:
      return "learner_status";
    case Topic::kEvalResults:
      return "eval_results";
  }
  return "?";
}

std::string ActorPartition(uint32_t actor_id) { return "actor-" + std::to_string(actor_id); }

std::optional<uint32_t> ActorOfPartitions(const std::vector<std::string>& partitions) {
  if (partitions.size() != 1 || partitions[0].rfind("actor-", 0) != 0) return std::nullopt;
  const std::string_view digits = std::string_view(partitions[0]).substr(6);
  if (digits.size() > 1 && digits[0] == '0') return std::nullopt;  // one spelling per id
  uint32_t id = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
  if (ec != std::errc() || end != digits.data() + digits.size()) return std::nullopt;
  return id;
}

Result<std::vector<std::string>> MatchedWriterPartitions(dds_entity_t reader, dds_instance_handle_t writer,
                                                         const std::string& name) {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer);
  if (ep == nullptr) return Status::NotFound("{}: writer {:016x} is not (or no longer) matched", name, writer);
  std::vector<std::string> out;
  uint32_t n = 0;
  char** ps = nullptr;
  if (ep->qos != nullptr && dds_qget_partition(ep->qos, &n, &ps)) {
    for (uint32_t i = 0; i < n; ++i) {
      out.emplace_back(ps[i]);
      dds_free(ps[i]);
    }
    dds_free(ps);
  }
  dds_builtintopic_free_endpoint(ep);
  return out;
}

namespace {

// Up to `max` (1..64) samples of `reader` taken serialized (dds_takecdr), given
// back however the caller leaves (an exception from its callback included).
struct TakenCdr {
  TakenCdr(dds_entity_t reader, int max)
      : n(dds_takecdr(reader, sd, static_cast<uint32_t>(std::clamp(max, 1, 64)), info, DDS_ANY_STATE)) {}
  ~TakenCdr() {
    for (int i = 0; i < n; ++i) ddsi_serdata_unref(sd[i]);
  }
  TakenCdr(const TakenCdr&) = delete;
  TakenCdr& operator=(const TakenCdr&) = delete;
  ddsi_serdata* sd[64] = {};
  dds_sample_info_t info[64];
  const dds_return_t n;  // how many, or the take's error (< 0)
};

}  // namespace

Result<int> TakeTrajectories(const Reader<law_wire_Trajectory>& reader, const TrajectoryBatchFn& fn, int max) {
  const TakenCdr taken(reader.handle(), max);
  if (taken.n < 0) return DdsError(taken.n, "take " + reader.name());
  std::vector<TrajectoryView> views;
  std::vector<dds_instance_handle_t> writers;
  std::vector<std::string> errors;
  reader.ReportRefusedOnReceipt([&](const SampleInfo&, const std::string& why) { errors.push_back(why); });
  // The views' buffers go back before the samples do.
  struct Refs {
    std::vector<std::pair<ddsi_serdata*, ddsrt_iovec_t>> held;
    ~Refs() {
      for (auto& [sd, ref] : held) ddsi_serdata_to_ser_unref(sd, &ref);
    }
  } refs;
  for (int i = 0; i < taken.n; ++i) {
    if (!taken.info[i].valid_data) continue;
    const uint32_t size = ddsi_serdata_size(taken.sd[i]);
    ddsrt_iovec_t ref{};
    ddsi_serdata* held = ddsi_serdata_to_ser_ref(taken.sd[i], 0, size, &ref);
    refs.held.push_back({held, ref});
    auto v = ParseTrajectoryCdr({static_cast<const char*>(ref.iov_base), static_cast<size_t>(ref.iov_len)});
    if (!v.ok()) {
      errors.push_back(v.status().message());
      continue;
    }
    views.push_back(*v);
    writers.push_back(taken.info[i].publication_handle);
  }
  if (!views.empty() || !errors.empty()) fn(views, writers, errors);
  return static_cast<int>(views.size() + errors.size());
}

Result<int> TakeSamples(dds_entity_t reader, const std::string& name, const dds_topic_descriptor_t& desc, int max,
                        const std::function<void(const void*, const SampleInfo&)>& each, const RefusedFn& refused) {
  const TakenCdr taken(reader, max);
  if (taken.n < 0) return DdsError(taken.n, "take " + name);
  // One deserialised sample, freed (contents and all) as it goes out of scope.
  struct Sample {
    const dds_topic_descriptor_t& desc;
    void* p = std::memset(dds_alloc(desc.m_size), 0, desc.m_size);
    ~Sample() { dds_sample_free(p, &desc, DDS_FREE_ALL); }
  };
  int handed = 0;
  for (int i = 0; i < taken.n; ++i) {
    if (!taken.info[i].valid_data) continue;
    const SampleInfo si{taken.info[i].publication_handle, taken.info[i].source_timestamp};
    const uint32_t size = ddsi_serdata_size(taken.sd[i]);
    char header[4] = {};
    ddsi_serdata_to_ser(taken.sd[i], 0, std::min<uint32_t>(size, 4), header);
    if (Status st = CheckDeserialisable({header, std::min<size_t>(size, 4)}, name); !st.ok()) {
      if (refused) refused(si, st.message());
      continue;
    }
    Sample sample{desc};
    if (!ddsi_serdata_to_sample(taken.sd[i], sample.p, nullptr, nullptr)) {
      if (refused) refused(si, fmt::format("{} sample: Cyclone cannot deserialise its {} bytes", name, size));
      continue;
    }
    ++handed;
    each(sample.p, si);
  }
  return handed;
}

const WriterIdentities::Identity& WriterIdentities::Lookup(
    dds_instance_handle_t w, const std::function<Result<std::vector<std::string>>()>& partitions) {
  if (auto it = ids_.find(w); it != ids_.end()) return it->second;
  auto parts = partitions();
  // Not matched (yet, or any longer): not cached, so a later sample looks again.
  if (!parts.ok()) {
    static thread_local Identity unknown;
    unknown = Identity{std::nullopt, parts.status().message()};
    return unknown;
  }
  if (ids_.size() >= max_writers_) {
    ids_.erase(order_.front());
    order_.pop_front();
  }
  order_.push_back(w);
  return ids_.emplace(w, Identity{ActorOfPartitions(*parts), fmt::format("'{}'", fmt::join(*parts, "', '"))})
      .first->second;
}

void WriterIdentities::Misattributed(dds_instance_handle_t w, const std::string& topic, uint32_t actor,
                                     const std::string& partitions) {
  auto it = ids_.find(w);
  if (it == ids_.end() || it->second.warned) return;
  it->second.warned = true;
  log_->warn("ignoring samples on {} that say actor {} from a writer in partition {} (logged once per writer)", topic,
             actor, core::Printable(partitions, 200));  // a sender's names: never raw into a log line
}

std::string TopicName(const std::string& run, Topic t) { return "law/" + run + "/" + TopicSuffix(t); }

std::string RunNameFrom(const std::string& text) {
  std::string out;
  for (char c : text) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (out.size() > 64) out.resize(64);
  return out.empty() ? "run" : out;
}

Status CheckRunName(const std::string& run) {
  if (run.empty() || run.size() > 64)
    return Status::InvalidArgument("run name '{}': must be 1 to 64 characters (has {})", run, run.size());
  for (char c : run)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_')
      return Status::InvalidArgument(
          "run name '{}': character '{}' is not a letter, digit or '_' (DDS topic names allow no other)", run, c);
  return Status::Ok();
}

Result<std::unique_ptr<Participant>> Participant::Create(int domain, std::string run) {
  LAW_RETURN_IF_ERROR(CheckRunName(run));
  // Without a configuration of the user's, the shipped loopback one (one host).
  setenv("CYCLONEDDS_URI", kDefaultCycloneConfig, /*overwrite=*/0);
  dds_entity_t pp =
      dds_create_participant(domain < 0 ? DDS_DOMAIN_DEFAULT : static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (pp < 0) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    const std::string u = uri ? uri : "";
    return DdsError(pp, fmt::format("create participant (domain {}, CYCLONEDDS_URI={})", domain,
                                    u == kDefaultCycloneConfig ? "the built-in loopback.xml" : u));
  }
  return std::unique_ptr<Participant>(new Participant(pp, std::move(run)));
}

Participant::~Participant() { dds_delete(pp_); }

Result<dds_entity_t> Participant::TopicEntity(Topic t, const dds_topic_descriptor_t& desc) {
  std::lock_guard lock(mu_);
  if (auto it = topics_.find(t); it != topics_.end()) return it->second;
  const std::string name = TopicName(run_, t);
  dds_entity_t topic = dds_create_topic(pp_, &desc, name.c_str(), nullptr, nullptr);
  if (topic < 0) return DdsError(topic, "create topic " + name);
  topics_[t] = topic;
  return topic;
}

Result<WaitSet> WaitSet::Create(Participant& pp) {
  dds_entity_t ws = dds_create_waitset(pp.handle());
  if (ws < 0) return DdsError(ws, "create waitset");
  dds_entity_t guard = dds_create_guardcondition(pp.handle());
  if (guard < 0) return DdsError(guard, "create guard condition");
  if (dds_return_t rc = dds_waitset_attach(ws, guard, 0); rc < 0) return DdsError(rc, "attach guard condition");
  return WaitSet(ws, guard);
}

Status WaitSet::AttachEntity(dds_entity_t e) {
  if (dds_return_t rc = dds_waitset_attach(ws_, e, e); rc < 0) return DdsError(rc, "attach to waitset");
  return Status::Ok();
}

bool WaitSet::Wait(double seconds) const {
  dds_attach_t xs[16];
  return dds_waitset_wait(ws_, xs, 16, static_cast<dds_duration_t>(seconds * 1e9)) > 0;
}

}  // namespace law::wire
