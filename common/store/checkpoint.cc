#include "common/store/checkpoint.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "common/core/clock.h"
#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "law_records.pb.h"

namespace law::store {
namespace {

constexpr uint32_t kMagic = core::FourCC("LAWC");
constexpr uint32_t kFormat = 2;  // 1: hand-framed, before core framing
namespace fs = std::filesystem;

}  // namespace

std::string EncodeCheckpoint(const Checkpoint& c) {
  records::CheckpointManifest m;
  m.set_format_version(kFormat);
  m.set_iteration(c.iteration);
  m.set_beta(c.beta);
  m.set_dataset_episodes(c.dataset_episodes);
  m.set_store_bytes(c.store_bytes);
  m.set_policy_version(c.policy_version);
  m.set_policy_config_json(c.policy_config_json);
  m.set_train_config_yaml(c.train_config_yaml);
  m.set_seed(c.seed);
  m.set_run_id(c.run_id);
  m.set_collected_steps(c.collected_steps);
  m.set_train_updates(c.train_updates);
  m.set_model_bytes(c.model.size());
  m.set_optimizer_bytes(c.optimizer.size());
  m.set_created_unix(core::UnixSeconds());
  for (double l : c.iteration_loss) m.add_iteration_loss(l);
  m.set_trained_records(c.trained_records);
  for (uint64_t r : c.version_records) m.add_version_records(r);
  core::ByteWriter w;
  w.Bytes(m.SerializeAsString());
  w.Bytes(c.model);
  w.Bytes(c.optimizer);
  return core::EncodeFrame(kMagic, kFormat, w.data());
}

core::Result<Checkpoint> DecodeCheckpoint(const std::string& b, const std::string& origin) {
  using core::Status;
  LAW_ASSIGN_OR_RETURN(core::FrameView frame, core::DecodeFrame(b, kMagic, kFormat, origin));
  core::ByteReader r(frame.payload, origin);
  LAW_ASSIGN_OR_RETURN(std::string_view manifest, r.Bytes("manifest"));
  LAW_ASSIGN_OR_RETURN(std::string_view model, r.Bytes("model"));
  LAW_ASSIGN_OR_RETURN(std::string_view optimizer, r.Bytes("optimizer"));
  LAW_RETURN_IF_ERROR(r.ExpectEnd());
  records::CheckpointManifest m;
  if (!m.ParseFromArray(manifest.data(), static_cast<int>(manifest.size())))
    return Status::Corruption("{}: manifest does not parse", origin);
  if (m.model_bytes() != model.size() || m.optimizer_bytes() != optimizer.size())
    return Status::Corruption("{}: manifest says {} model + {} optimizer bytes, the file holds {} + {}", origin,
                              m.model_bytes(), m.optimizer_bytes(), model.size(), optimizer.size());
  Checkpoint c;
  c.model = std::string(model);
  c.optimizer = std::string(optimizer);
  c.iteration = m.iteration();
  c.beta = m.beta();
  c.dataset_episodes = m.dataset_episodes();
  c.store_bytes = m.store_bytes();
  c.policy_version = m.policy_version();
  c.policy_config_json = m.policy_config_json();
  c.train_config_yaml = m.train_config_yaml();
  c.seed = m.seed();
  c.run_id = m.run_id();
  c.collected_steps = m.collected_steps();
  c.train_updates = m.train_updates();
  c.iteration_loss.assign(m.iteration_loss().begin(), m.iteration_loss().end());
  c.trained_records = m.trained_records();
  c.version_records.assign(m.version_records().begin(), m.version_records().end());
  return c;
}

std::string CheckpointPath(const std::string& dir, uint64_t iteration) {
  char name[32];
  std::snprintf(name, sizeof(name), "ckpt-%06llu.law", static_cast<unsigned long long>(iteration));
  return (fs::path(dir) / name).string();
}

namespace {
std::vector<std::string> ListCheckpoints(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("ckpt-", 0) == 0 && name.size() > 9 && name.substr(name.size() - 4) == ".law")
      out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

core::Status SaveCheckpoint(const std::string& dir, const Checkpoint& c, int keep) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return core::Status::IoError("cannot create '{}': {}", dir, ec.message());
  LAW_RETURN_IF_ERROR(
      core::WriteFileAtomic(CheckpointPath(dir, c.iteration), EncodeCheckpoint(c), "checkpoint.writing"));
  core::CrashPoint("checkpoint.saved");
  auto all = ListCheckpoints(dir);
  for (size_t i = 0; keep > 0 && i + keep < all.size(); ++i)
    if (!fs::remove(all[i], ec) && ec)
      return core::Status::IoError("cannot remove old checkpoint '{}': {}", all[i], ec.message());
  return core::Status::Ok();
}

core::Result<Checkpoint> LoadCheckpoint(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(std::string bytes, core::ReadFile(path));
  return DecodeCheckpoint(bytes, path);
}

core::Result<Checkpoint> LoadLatestCheckpoint(const std::string& dir, std::vector<std::string>* skipped) {
  auto all = ListCheckpoints(dir);
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    auto c = LoadCheckpoint(*it);
    if (c.ok()) return c;
    if (skipped) skipped->push_back(c.status().ToString());
  }
  return core::Status::NotFound("no valid checkpoint in '{}' ({} damaged)", dir, skipped ? skipped->size() : 0);
}

}  // namespace law::store
