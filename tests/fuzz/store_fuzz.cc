// The trajectory store's reader (TrajectoryStore::OpenReadOnly + Read, what `law store
// stats/list` and a resuming learner run) on arbitrary files. Two kinds of input, by
// the first byte:
//   even: the rest is the file as it is (damaged headers, torn tails, foreign bytes);
//   odd:  the rest is records, each [u16 little-endian length][payload], that the
//         harness frames with valid CRCs (as Append does), so mutated payloads get past
//         the frame checks to the key decoder; bit 1 set tears the file, cutting the
//         last (first byte >> 2) bytes.
// Checked: the scan's counts add up to the file, every record the open counts reads
// back, and nothing past them does.
#include <cstdio>
#include <cstdlib>

#include "common/core/framing.h"
#include "common/store/trajectory_store.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

// The store's frame (docs/ARCHITECTURE.md, "Why this store"): magic "LAWT", version 1.
constexpr uint32_t kMagic = law::core::FourCC("LAWT");
constexpr uint32_t kVersion = 1;

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "store_fuzz: %s\n", what);
  std::abort();
}

std::string FramedFile(std::string_view in, uint8_t mode) {
  std::string file;
  while (in.size() >= 2) {
    size_t n = static_cast<uint8_t>(in[0]) | static_cast<size_t>(static_cast<uint8_t>(in[1])) << 8;
    in.remove_prefix(2);
    n = std::min(n, in.size());
    file += law::core::EncodeFrame(kMagic, kVersion, in.substr(0, n));
    in.remove_prefix(n);
  }
  if (mode & 2) file.resize(file.size() - std::min<size_t>(file.size(), mode >> 2));
  return file;
}

void Check(const std::string& path, uint64_t file_size, bool with_keys) {
  std::vector<law::store::TrajectoryKey> keys;
  auto store = law::store::TrajectoryStore::OpenReadOnly(path, with_keys ? &keys : nullptr);
  if (!store.ok()) {
    if (!with_keys) Fail("OpenReadOnly without keys failed (damage is skipped and reported, not an error)");
    return;  // a record with valid CRCs whose key does not decode is an error naming it
  }
  const auto& scan = store->scan();
  if (store->bytes() > file_size || store->bytes() + scan.torn_tail_bytes != file_size ||
      scan.damaged_bytes > file_size || (scan.damaged_records == 0) != (scan.damaged_bytes == 0))
    Fail("the scan's byte counts do not add up to the file");
  if (with_keys && keys.size() != store->size()) Fail("one key per record expected");
  for (size_t i = 0; i < store->size(); ++i)
    if (!store->Read(i).ok()) Fail("a record the open counted does not read back");
  if (store->Read(store->size()).ok()) Fail("a record past the end reads");
  if (store->Append("x").ok()) Fail("a read-only store appended");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  law::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static law::fuzz::MemoryFile file("store_fuzz");
  if (size == 0) return 0;
  const std::string_view rest = law::fuzz::AsView(data + 1, size - 1);
  const std::string bytes = data[0] & 1 ? FramedFile(rest, data[0]) : std::string(rest);
  const std::string& path = file.Write(bytes);
  Check(path, bytes.size(), /*with_keys=*/false);
  Check(path, bytes.size(), /*with_keys=*/true);
  return 0;
}
