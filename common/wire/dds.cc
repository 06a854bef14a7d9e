#include "common/wire/dds.h"

#include <cctype>
#include <cstdlib>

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
  const std::string digits = partitions[0].substr(6);
  if (digits.empty() || digits.size() > 10 || (digits.size() > 1 && digits[0] == '0')) return std::nullopt;
  uint64_t id = 0;
  for (char c : digits) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
    id = id * 10 + static_cast<uint64_t>(c - '0');
  }
  if (id > UINT32_MAX) return std::nullopt;
  return static_cast<uint32_t>(id);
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
