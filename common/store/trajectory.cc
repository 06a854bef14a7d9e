#include "common/store/trajectory.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/wire_format_lite.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <set>
#include <tuple>

#include "common/agent/agent.h"
#include "common/core/log.h"
#include "law_records.pb.h"

namespace law::store {
namespace {

// Protobuf logs an ERROR line for every string field with invalid UTF-8 it
// parses, and such bytes come from peers: a record like that is refused with
// its own error, so protobuf's lines go to the store's logger, the first of
// each kind only (a bounded set), instead of one line per hostile sample.
void ProtobufLogOnce(google::protobuf::LogLevel level, const char* file, int line, const std::string& message) {
  static std::mutex mu;
  static std::set<std::string> seen;
  std::lock_guard lock(mu);
  const std::string kind = message.substr(0, message.find(" when "));
  if (seen.size() >= 32 || !seen.insert(kind).second) return;
  core::Logger("store")->warn("protobuf ({}:{}): {} (logged once)", file, line, message);
}

void RouteProtobufLogs() {
  static std::once_flag once;
  std::call_once(once, [] { google::protobuf::SetLogHandler(&ProtobufLogOnce); });
}

// Both decoders refuse a record of another schema with the same words.
core::Status CheckSchema(uint64_t version, const std::string& origin) {
  if (version != kTrajectorySchemaVersion)
    return core::Status::Corruption("{}: trajectory schema version {}, this build reads {}", origin, version,
                                    kTrajectorySchemaVersion);
  return core::Status::Ok();
}

core::Status NotARecord(std::string_view bytes, const std::string& origin) {
  return core::Status::Corruption("{}: not a trajectory record ({} bytes)", origin, bytes.size());
}

}  // namespace

std::string EncodeTrajectory(const TrajectoryRecord& t) {
  records::Trajectory p;
  p.set_episode_id(t.episode_id);
  p.set_scene_id(t.scene_id);
  for (int tok : t.instruction_tokens) p.add_instruction_tokens(tok);
  p.set_depth_size(t.depth_size);
  p.set_rgb_size(t.rgb_size);
  for (const auto& s : t.steps) {
    auto* q = p.add_steps();
    q->set_depth(std::string(reinterpret_cast<const char*>(s.depth.data()), s.depth.size() * 2));
    q->set_rgb(std::string(reinterpret_cast<const char*>(s.rgb.data()), s.rgb.size()));
    q->set_prev_action(s.prev_action);
    q->set_oracle_action(s.oracle_action);
    q->set_taken_action(s.taken_action);
    q->set_oracle_action_2(s.oracle_action_2);
    auto* pose = q->mutable_pose();
    pose->set_x(s.pose.position.x());
    pose->set_y(s.pose.position.y());
    pose->set_z(s.pose.position.z());
    pose->set_qx(s.pose.rotation.x());
    pose->set_qy(s.pose.rotation.y());
    pose->set_qz(s.pose.rotation.z());
    pose->set_qw(s.pose.rotation.w());
    q->set_progress(s.progress);
  }
  auto* o = p.mutable_outcome();
  o->set_stopped(t.stopped);
  o->set_success(t.success);
  o->set_distance_to_goal(t.distance_to_goal);
  o->set_steps(static_cast<int>(t.steps.size()));
  p.set_policy_version(t.policy_version);
  p.set_beta(t.beta);
  p.set_actor_id(t.actor_id);
  p.set_run_id(t.run_id);
  p.set_seq(t.seq);
  p.set_oracle(t.oracle);
  p.set_dagger_iteration(t.dagger_iteration);
  p.set_schema_version(kTrajectorySchemaVersion);
  return p.SerializeAsString();
}

namespace {

// Walks a message's wire format once: the length-delimited fields numbered
// `a` or `b` go to on_field(number, bytes) as views into `bytes` (in order);
// every other field is copied to *rest, for protobuf to parse. So the images
// of a record are checked where they are and copied at most once. False if
// the bytes are not a well-formed message.
template <class F>
bool SplitFields(std::string_view bytes, int a, int b, std::string* rest, F&& on_field) {
  using google::protobuf::internal::WireFormatLite;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  google::protobuf::io::StringOutputStream rest_stream(rest);
  google::protobuf::io::CodedOutputStream out(&rest_stream);
  while (uint32_t tag = in.ReadTag()) {
    const int field = WireFormatLite::GetTagFieldNumber(tag);
    if ((field == a || field == b) &&
        WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      uint32_t length = 0;
      if (!in.ReadVarint32(&length) || length > bytes.size() - static_cast<size_t>(in.CurrentPosition())) return false;
      on_field(field, bytes.substr(static_cast<size_t>(in.CurrentPosition()), length));
      if (!in.Skip(static_cast<int>(length))) return false;
    } else if (!WireFormatLite::SkipField(&in, tag, &out)) {
      return false;
    }
  }
  return in.CurrentPosition() == static_cast<int>(bytes.size());
}

// Parses and validates a record (schema version, sizes, ranges, finite
// numbers) without copying its images: the header goes to *t (steps left
// empty), each step to on_step(index, step without images, depth, rgb).
template <class F>
core::Status ParseTrajectory(std::string_view bytes, const std::string& origin, TrajectoryRecord* t, RecordFault* fault,
                             F&& on_step) {
  using T = records::Trajectory;
  RecordFault ignored;
  RecordFault& why = fault ? *fault : ignored;
  why = RecordFault::kNotARecord;
  RouteProtobufLogs();
  std::string header_bytes;
  std::vector<std::string_view> step_bytes;
  if (!SplitFields(bytes, T::kStepsFieldNumber, T::kStepsFieldNumber, &header_bytes,
                   [&](int, std::string_view v) { step_bytes.push_back(v); }))
    return NotARecord(bytes, origin);
  records::Trajectory p;
  if (!p.ParseFromString(header_bytes)) return NotARecord(bytes, origin);
  why = RecordFault::kSchema;
  LAW_RETURN_IF_ERROR(CheckSchema(p.schema_version(), origin));
  why = RecordFault::kImage;
  t->episode_id = p.episode_id();
  t->scene_id = p.scene_id();
  t->instruction_tokens.assign(p.instruction_tokens().begin(), p.instruction_tokens().end());
  t->depth_size = p.depth_size();
  t->rgb_size = p.rgb_size();
  if (t->depth_size <= 0 || t->depth_size > 4096 || t->rgb_size <= 0 || t->rgb_size > 4096)
    return core::Status::Corruption("{}: episode {}: image sizes depth {} rgb {}", origin, t->episode_id, t->depth_size,
                                    t->rgb_size);
  t->stopped = p.outcome().stopped();
  t->success = p.outcome().success();
  t->distance_to_goal = p.outcome().distance_to_goal();
  t->policy_version = p.policy_version();
  t->beta = p.beta();
  t->actor_id = p.actor_id();
  t->run_id = p.run_id();
  t->seq = p.seq();
  t->oracle = p.oracle();
  t->dagger_iteration = p.dagger_iteration();
  const size_t dn = static_cast<size_t>(t->depth_size) * t->depth_size,
               rn = static_cast<size_t>(t->rgb_size) * t->rgb_size * 3;
  records::Step q;
  std::string rest;
  for (size_t i = 0; i < step_bytes.size(); ++i) {
    using S = records::Step;
    std::string_view depth, rgb;  // the last occurrence wins, as protobuf's own parser does
    rest.clear();
    why = RecordFault::kNotARecord;
    if (!SplitFields(step_bytes[i], S::kDepthFieldNumber, S::kRgbFieldNumber, &rest,
                     [&](int field, std::string_view v) { (field == S::kDepthFieldNumber ? depth : rgb) = v; }) ||
        !q.ParseFromString(rest))
      return core::Status::Corruption("{}: episode {} step {}: not a step record", origin, t->episode_id, i);
    why = RecordFault::kImage;
    if (depth.size() != dn * 2 || rgb.size() != rn)
      return core::Status::Corruption("{}: episode {} step {}: depth {} bytes (want {}), rgb {} bytes (want {})",
                                      origin, t->episode_id, i, depth.size(), dn * 2, rgb.size(), rn);
    why = RecordFault::kAction;
    for (int a : {q.oracle_action(), q.taken_action()})
      if (!agent::IsValidAction(a))
        return core::Status::Corruption("{}: episode {} step {}: action {}", origin, t->episode_id, i, a);
    for (int a : {q.prev_action(), q.oracle_action_2()})  // -1 = none
      if (a != -1 && !agent::IsValidAction(a))
        return core::Status::Corruption("{}: episode {} step {}: previous/second action {} out of range", origin,
                                        t->episode_id, i, a);
    why = RecordFault::kNumber;
    const auto& qp = q.pose();
    for (float v : {qp.x(), qp.y(), qp.z(), qp.qx(), qp.qy(), qp.qz(), qp.qw()})
      if (!std::isfinite(v))
        return core::Status::Corruption("{}: episode {} step {}: pose value {} is not finite", origin, t->episode_id, i,
                                        v);
    if (!std::isfinite(q.progress()))
      return core::Status::Corruption("{}: episode {} step {}: progress {} is not finite", origin, t->episode_id, i,
                                      q.progress());
    on_step(i, q, depth, rgb);
  }
  why = RecordFault::kNone;
  return core::Status::Ok();
}

}  // namespace

core::Result<TrajectoryRecord> DecodeTrajectory(std::string_view bytes, const std::string& origin, RecordFault* fault) {
  TrajectoryRecord t;
  LAW_RETURN_IF_ERROR(ParseTrajectory(
      bytes, origin, &t, fault, [&](size_t, const records::Step& q, std::string_view depth, std::string_view rgb) {
        StepRecord s;
        s.depth.resize(depth.size() / 2);
        std::memcpy(s.depth.data(), depth.data(), depth.size());
        s.rgb.assign(rgb.begin(), rgb.end());
        s.prev_action = q.prev_action();
        s.oracle_action = q.oracle_action();
        s.taken_action = q.taken_action();
        s.oracle_action_2 = q.oracle_action_2();
        s.pose.position = geometry::Vec3(q.pose().x(), q.pose().y(), q.pose().z());
        s.pose.rotation = geometry::Quat(q.pose().qw(), q.pose().qx(), q.pose().qy(), q.pose().qz());
        s.progress = q.progress();
        t.steps.push_back(std::move(s));
      }));
  return t;
}

core::Result<TrajectorySummary> ValidateTrajectory(std::string_view bytes, const std::string& origin,
                                                   RecordFault* fault) {
  TrajectorySummary r;
  LAW_RETURN_IF_ERROR(ParseTrajectory(bytes, origin, &r.header, fault,
                                      [&](size_t i, const records::Step& q, std::string_view, std::string_view) {
                                        const float p = q.progress();
                                        r.progress_min = i == 0 ? p : std::min(r.progress_min, p);
                                        r.progress_max = i == 0 ? p : std::max(r.progress_max, p);
                                        ++r.steps;
                                      }));
  return r;
}

TrajectorySummary Summarize(const TrajectoryRecord& t) {
  TrajectorySummary r;
  r.header = t;
  r.header.steps.clear();
  r.steps = t.steps.size();
  for (size_t i = 0; i < t.steps.size(); ++i) {
    const float p = t.steps[i].progress;
    r.progress_min = i == 0 ? p : std::min(r.progress_min, p);
    r.progress_max = i == 0 ? p : std::max(r.progress_max, p);
  }
  return r;
}

bool TrajectoryKey::operator<(const TrajectoryKey& o) const {
  return std::tie(actor_id, run_id, seq) < std::tie(o.actor_id, o.run_id, o.seq);
}

core::Result<TrajectoryKey> DecodeTrajectoryKey(std::string_view bytes, const std::string& origin) {
  using google::protobuf::internal::WireFormatLite;
  using T = records::Trajectory;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  uint64_t actor = 0, iteration = 0, schema = 0;
  TrajectoryKey k;
  // The varint fields of the key, by field number.
  const std::pair<int, uint64_t*> varints[] = {{T::kActorIdFieldNumber, &actor},
                                               {T::kRunIdFieldNumber, &k.run_id},
                                               {T::kSeqFieldNumber, &k.seq},
                                               {T::kDaggerIterationFieldNumber, &iteration},
                                               {T::kPolicyVersionFieldNumber, &k.policy_version},
                                               {T::kSchemaVersionFieldNumber, &schema}};
  while (uint32_t tag = in.ReadTag()) {
    const int field = WireFormatLite::GetTagFieldNumber(tag);
    const auto type = WireFormatLite::GetTagWireType(tag);
    uint64_t* slot = nullptr;
    for (const auto& [number, p] : varints)
      if (number == field && type == WireFormatLite::WIRETYPE_VARINT) slot = p;
    bool ok;
    if (slot)
      ok = in.ReadVarint64(slot);
    else if (field == T::kEpisodeIdFieldNumber && type == WireFormatLite::WIRETYPE_LENGTH_DELIMITED)
      ok = WireFormatLite::ReadString(&in, &k.episode_id);
    else if (field == T::kOutcomeFieldNumber && type == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      std::string outcome;
      records::Outcome o;
      ok = WireFormatLite::ReadBytes(&in, &outcome) && o.ParseFromString(outcome);
      k.success = ok && o.success();
    } else
      ok = WireFormatLite::SkipField(&in, tag);
    if (!ok) return NotARecord(bytes, origin);
  }
  if (in.CurrentPosition() != static_cast<int>(bytes.size())) return NotARecord(bytes, origin);
  // schema_version is a uint32 field: protobuf keeps the low 32 bits of a longer varint,
  // and so must this check, or a record that DecodeTrajectory and the ingest accept
  // would stop every later open of the store.
  LAW_RETURN_IF_ERROR(CheckSchema(static_cast<uint32_t>(schema), origin));
  k.actor_id = static_cast<uint32_t>(actor);
  k.dagger_iteration = static_cast<int>(static_cast<int32_t>(iteration));
  return k;
}

}  // namespace law::store
