#include "learner/run_dir.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/core/fileio.h"
#include "common/core/rng.h"
#include "common/image/plot.h"

namespace law::learner {

using core::Status;
namespace fs = std::filesystem;

namespace {

std::string In(const std::string& dir, const char* name) { return (fs::path(dir) / name).string(); }

core::Result<uint64_t> ReadRunId(const std::string& file) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(file));
  auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("run_id") || !j["run_id"].is_string())
    return Status::Corruption("{}: expected {{\"run_id\": \"<hex>\"}}", file);
  const std::string hex = j["run_id"].get<std::string>();
  char* end = nullptr;
  errno = 0;
  const uint64_t id = std::strtoull(hex.c_str(), &end, 16);
  if (hex.empty() || hex.size() > 16 || *end != '\0' || errno != 0 || id == 0)
    return Status::Corruption("{}: run_id '{}' is not a non-zero 64-bit hex number", file, hex);
  return id;
}

}  // namespace

core::Result<RunDir> RunDir::Open(const std::string& path, bool resume) {
  RunDir d;
  d.path_ = path;
  std::error_code ec;
  fs::create_directories(d.checkpoints_dir(), ec);
  if (ec) return Status::IoError("cannot create run directory '{}': {}", d.checkpoints_dir(), ec.message());
  const std::string id_file = In(path, "run.json");
  const bool has_id = fs::exists(id_file, ec);
  if (!resume) {
    const bool has_store = fs::exists(d.store_path(), ec) && fs::file_size(d.store_path(), ec) > 0;
    const bool has_ckpt = !fs::is_empty(d.checkpoints_dir(), ec);
    if (has_id || has_store || has_ckpt)
      return Status::InvalidArgument("run dir '{}' already holds a run ({}): pass --resume, or use a new --run-dir",
                                     path,
                                     has_ckpt    ? "checkpoints"
                                     : has_store ? "trajectories"
                                                 : "run.json");
  }
  if (has_id) {
    LAW_ASSIGN_OR_RETURN(d.run_id_, ReadRunId(id_file));
  } else {
    d.run_id_ = core::RandomId();
    LAW_RETURN_IF_ERROR(
        core::WriteFileAtomic(id_file, nlohmann::json{{"run_id", fmt::format("{:016x}", d.run_id_)}}.dump() + "\n"));
  }
  return d;
}

std::string RunDir::store_path() const { return In(path_, "trajectories.log"); }
std::string RunDir::checkpoints_dir() const { return In(path_, "checkpoints"); }

Status RunDir::WriteConfig(const std::string& yaml) const {
  return core::WriteFileAtomic(In(path_, "config.yaml"), yaml);
}

Status RunDir::AppendLine(const std::string& file_name, const std::string& json_line) const {
  const std::string file = In(path_, file_name.c_str());
  const bool existed = ::access(file.c_str(), F_OK) == 0;
  int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) return Status::IoError("cannot open '{}': {}", file, std::strerror(errno));
  if (!existed) (void)core::SyncDirectoryOf(file);  // the new name survives a power loss (its data: fdatasync below)
  const std::string line = json_line + "\n";
  const ssize_t n = ::write(fd, line.data(), line.size());
  const int err = errno;
  const bool synced = ::fdatasync(fd) == 0;
  ::close(fd);
  if (n != static_cast<ssize_t>(line.size()) || !synced)
    return Status::IoError("cannot append to '{}': {}", file, std::strerror(n < 0 ? err : errno));
  return Status::Ok();
}

Status RunDir::PlotTraining(const std::vector<double>& loss, const std::vector<double>& accuracy) const {
  return image::PlotLines(In(path_, "training.png"), "DAgger training (" + path_ + ")", "iteration",
                          {{"loss", loss, {220, 60, 40}}, {"accuracy", accuracy, {40, 80, 230}}});
}

}  // namespace law::learner
