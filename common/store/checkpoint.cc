#include "common/store/checkpoint.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "common/core/fileio.h"
#include "law_records.pb.h"

namespace law::store {
namespace {

constexpr char kMagic[8] = {'L', 'A', 'W', 'C', 'K', 'P', 'T', '1'};
constexpr uint32_t kFormat = 1;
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
  m.set_collected_steps(c.collected_steps);
  m.set_train_updates(c.train_updates);
  m.set_model_bytes(c.model.size());
  m.set_model_crc(core::Crc32(c.model));
  m.set_optimizer_bytes(c.optimizer.size());
  m.set_optimizer_crc(core::Crc32(c.optimizer));
  m.set_created_unix(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  for (double l : c.iteration_loss) m.add_iteration_loss(l);
  std::string manifest = m.SerializeAsString();
  // [magic][u64 manifest length][u32 manifest crc][manifest][model][optimizer]
  std::string out(kMagic, 8);
  uint64_t n = manifest.size();
  uint32_t crc = core::Crc32(manifest);
  out.append(reinterpret_cast<const char*>(&n), 8);
  out.append(reinterpret_cast<const char*>(&crc), 4);
  out += manifest;
  out += c.model;
  out += c.optimizer;
  return out;
}

core::Result<Checkpoint> DecodeCheckpoint(const std::string& b, const std::string& origin) {
  using core::Status;
  if (b.size() < 20 || std::memcmp(b.data(), kMagic, 8) != 0) return Status::Corruption("{}: not a LAW checkpoint", origin);
  uint64_t n;
  uint32_t crc;
  std::memcpy(&n, b.data() + 8, 8);
  std::memcpy(&crc, b.data() + 16, 4);
  if (n > b.size() - 20) return Status::Corruption("{}: truncated manifest ({} bytes declared, {} present)", origin, n, b.size() - 20);
  std::string manifest = b.substr(20, n);
  if (core::Crc32(manifest) != crc) return Status::Corruption("{}: manifest CRC mismatch", origin);
  records::CheckpointManifest m;
  if (!m.ParseFromString(manifest)) return Status::Corruption("{}: manifest does not parse", origin);
  if (m.format_version() != kFormat)
    return Status::Corruption("{}: checkpoint format {} (this build reads {})", origin, m.format_version(), kFormat);
  const uint64_t body = b.size() - 20 - n;
  if (body != m.model_bytes() + m.optimizer_bytes())
    return Status::Corruption("{}: truncated: {} bytes of model and optimizer, manifest says {} + {}", origin, body,
                              m.model_bytes(), m.optimizer_bytes());
  Checkpoint c;
  c.model = b.substr(20 + n, m.model_bytes());
  c.optimizer = b.substr(20 + n + m.model_bytes(), m.optimizer_bytes());
  if (core::Crc32(c.model) != m.model_crc()) return Status::Corruption("{}: model CRC mismatch", origin);
  if (core::Crc32(c.optimizer) != m.optimizer_crc()) return Status::Corruption("{}: optimizer CRC mismatch", origin);
  c.iteration = m.iteration();
  c.beta = m.beta();
  c.dataset_episodes = m.dataset_episodes();
  c.store_bytes = m.store_bytes();
  c.policy_version = m.policy_version();
  c.policy_config_json = m.policy_config_json();
  c.train_config_yaml = m.train_config_yaml();
  c.seed = m.seed();
  c.collected_steps = m.collected_steps();
  c.train_updates = m.train_updates();
  c.iteration_loss.assign(m.iteration_loss().begin(), m.iteration_loss().end());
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
    if (name.rfind("ckpt-", 0) == 0 && name.size() > 9 && name.substr(name.size() - 4) == ".law") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

core::Status SaveCheckpoint(const std::string& dir, const Checkpoint& c, int keep) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return core::Status::IoError("cannot create '{}': {}", dir, ec.message());
  LAW_RETURN_IF_ERROR(core::WriteFileAtomic(CheckpointPath(dir, c.iteration), EncodeCheckpoint(c)));
  auto all = ListCheckpoints(dir);
  for (size_t i = 0; keep > 0 && i + keep < all.size(); ++i) fs::remove(all[i], ec);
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
