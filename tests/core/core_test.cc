#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <set>

#include "common/core/fileio.h"
#include "common/core/rng.h"
#include "common/core/status.h"
#include "common/core/thread_pool.h"

namespace law::core {
namespace {

TEST(Status, OkAndErrorCarryCodeAndMessage) {
  Status ok;
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.ToString(), "OK");
  Status e = Status::Corruption("file '{}': bad field {}", "a.glb", 7);
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.code(), StatusCode::kCorruption);
  EXPECT_EQ(e.ToString(), "Corruption: file 'a.glb': bad field 7");
  EXPECT_EQ(e.WithContext("load").message(), "load: file 'a.glb': bad field 7");
}

Result<int> Half(int x) {
  if (x % 2) return Status::InvalidArgument("{} is odd", x);
  return x / 2;
}

Status Quarter(int x, int* out) {
  LAW_ASSIGN_OR_RETURN(int h, Half(x));
  LAW_ASSIGN_OR_RETURN(*out, Half(h));
  return Status::Ok();
}

TEST(Result, PropagatesTheFirstError) {
  int q = 0;
  EXPECT_TRUE(Quarter(12, &q).ok());
  EXPECT_EQ(q, 3);
  Status s = Quarter(6, &q);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "3 is odd");
  Result<int> r = Status::Ok();  // an OK status is not a value: becomes Internal
  EXPECT_EQ(r.status().code(), StatusCode::kInternal);
}

TEST(Rng, SameSeedSameStreamAndUniformBounds) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs |= x != c.NextU64();
    double u = a.Uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    int64_t k = a.UniformInt(-3, 3);
    EXPECT_GE(k, -3);
    EXPECT_LE(k, 3);
    b.Uniform();
    b.UniformInt(-3, 3);
  }
  EXPECT_TRUE(differs);
  // Every value of a small range shows up.
  std::set<int64_t> seen;
  for (int i = 0; i < 200; ++i) seen.insert(a.UniformInt(0, 4));
  EXPECT_EQ(seen.size(), 5u);
}

TEST(ThreadPool, VisitsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    for (int round = 0; round < 20; ++round) {
      std::vector<std::atomic<int>> hits(37);
      pool.ParallelFor(37, [&](int i) { hits[i]++; });
      for (auto& h : hits) EXPECT_EQ(h.load(), 1);
    }
  }
}

TEST(FileIo, AtomicWriteRoundTripAndMissingFile) {
  auto dir = std::filesystem::temp_directory_path() / "law_core_test";
  std::filesystem::create_directories(dir);
  std::string path = (dir / "x.bin").string();
  std::string data("a\0b\xff", 4);
  ASSERT_TRUE(WriteFileAtomic(path, data).ok());
  auto back = ReadFile(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, data);
  auto missing = ReadFile((dir / "nope").string());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("nope"), std::string::npos);
  EXPECT_EQ(WriteFileAtomic("/nonexistent-dir/x", "y").code(), StatusCode::kIoError);
}

TEST(Crc32, MatchesTheStandardCheckValue) { EXPECT_EQ(Crc32("123456789"), 0xCBF43926u); }

}  // namespace
}  // namespace law::core
