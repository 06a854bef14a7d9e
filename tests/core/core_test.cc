#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "common/core/status.h"
#include "common/core/text.h"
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

TEST(ThreadPool, AThrowingTaskIsRethrownOnTheCallerAndThePoolGoesOn) {
  for (int threads : {1, 3}) {
    ThreadPool pool(threads);
    std::atomic<int> ran{0};
    EXPECT_THROW(pool.ParallelFor(20,
                                  [&](int i) {
                                    ++ran;
                                    if (i % 7 == 3) throw std::runtime_error("task " + std::to_string(i));
                                  }),
                 std::runtime_error);
    EXPECT_EQ(ran.load(), 20);  // the other indices still ran
    std::atomic<int> again{0};
    pool.ParallelFor(10, [&](int) { ++again; });  // no worker died of it
    EXPECT_EQ(again.load(), 10);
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

// Files written while the CRC came from zlib stay readable: ISA-L's value is
// zlib's for every length around its block sizes, and when chained.
TEST(Crc32, EqualsZlibAtEveryLengthAndWhenChained) {
  std::string data(70000, '\0');
  uint32_t x = 12345;
  for (char& c : data) c = static_cast<char>((x = x * 1103515245u + 12345u) >> 24);
  auto zlib = [](std::string_view d, uint32_t crc) {
    return static_cast<uint32_t>(::crc32(crc, reinterpret_cast<const Bytef*>(d.data()), static_cast<uInt>(d.size())));
  };
  for (size_t n = 0; n < 300; ++n)
    ASSERT_EQ(Crc32(std::string_view(data).substr(0, n)), zlib(data.substr(0, n), 0)) << n;
  for (size_t n : {1023u, 1024u, 4095u, 4096u, 65537u, 70000u})
    EXPECT_EQ(Crc32(std::string_view(data).substr(0, n)), zlib(data.substr(0, n), 0)) << n;
  const std::string_view a = std::string_view(data).substr(0, 333), b = std::string_view(data).substr(333);
  EXPECT_EQ(Crc32(b, Crc32(a)), zlib(data, 0));
}

TEST(Framing, HeaderIsLittleEndianAndRoundTrips) {
  constexpr uint32_t kTag = FourCC("TEST");
  EXPECT_EQ(kTag, 0x54534554u);  // 'T' 'E' 'S' 'T' as little-endian bytes
  const std::string f = EncodeFrame(kTag, 3, "payload");
  ASSERT_EQ(f.size(), kFrameHeaderSize + 7);
  EXPECT_EQ(f.substr(0, 4), "TEST");
  EXPECT_EQ(static_cast<uint8_t>(f[4]), 3);  // version, low byte first
  EXPECT_EQ(static_cast<uint8_t>(f[8]), 7);  // payload length, low byte first
  EXPECT_EQ(f.substr(kFrameHeaderSize), "payload");
  auto v = DecodeFrame(f, kTag, 3, "f");
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(v->version, 3u);
  EXPECT_EQ(v->payload, "payload");
}

TEST(Framing, EveryDamageIsOneNamedError) {
  constexpr uint32_t kTag = FourCC("TEST");
  const std::string f = EncodeFrame(kTag, 2, "some payload bytes");
  auto message = [&](const std::string& bytes, uint32_t magic = FourCC("TEST"), uint32_t max_version = 2) {
    auto r = DecodeFrame(bytes, magic, max_version, "blob.bin");
    EXPECT_EQ(r.status().code(), StatusCode::kCorruption);
    EXPECT_NE(r.status().message().find("blob.bin"), std::string::npos);
    return r.status().message();
  };
  EXPECT_NE(message(f, FourCC("LAWT")).find("magic 'TEST', expected 'LAWT'"), std::string::npos);
  EXPECT_NE(message(f, kTag, 1).find("format version 2, this build reads versions 1 to 1"), std::string::npos);
  EXPECT_NE(message(f.substr(0, 10)).find("shorter than a 24-byte header"), std::string::npos);
  EXPECT_NE(message(f.substr(0, f.size() - 1)).find("declares 18 payload bytes but 17"), std::string::npos);
  std::string flipped = f;
  flipped[kFrameHeaderSize + 3] ^= 1;
  EXPECT_NE(message(flipped).find("payload CRC mismatch"), std::string::npos);
  std::string header = f;
  header[9] ^= 1;  // the length: caught by the header CRC before it is trusted
  EXPECT_NE(message(header).find("header CRC mismatch"), std::string::npos);
}

TEST(Framing, ByteReaderReadsWhatTheWriterWroteAndRefusesShortInput) {
  ByteWriter w;
  w.U32(0xdeadbeef);
  w.U64(1ull << 40);
  w.Bytes("abc");
  const std::string data = w.Take();
  EXPECT_EQ(data.size(), 4u + 8u + 8u + 3u);
  ByteReader r(data, "parts");
  EXPECT_EQ(*r.U32("magic"), 0xdeadbeefu);
  EXPECT_EQ(*r.U64("count"), 1ull << 40);
  EXPECT_EQ(*r.Bytes("name"), "abc");
  EXPECT_TRUE(r.ExpectEnd().ok());
  const std::string shorter = data.substr(0, data.size() - 1), longer = data + "x";  // the readers view them
  ByteReader short_read(shorter, "parts");
  (void)short_read.U32("magic");
  (void)short_read.U64("count");
  auto s = short_read.Bytes("name");
  EXPECT_NE(s.status().message().find("name declares 3 bytes at offset 20 but only 2 remain"), std::string::npos)
      << s.status().ToString();
  ByteReader extra(longer, "parts");
  (void)extra.U32("a");
  (void)extra.U64("b");
  (void)extra.Bytes("c");
  EXPECT_NE(extra.ExpectEnd().message().find("1 unexpected bytes"), std::string::npos);
}

TEST(DeriveSeed, OneStreamPerPurposeAndIndex) {
  EXPECT_EQ(DeriveSeed(7, "episode-order", {1, 2}), DeriveSeed(7, "episode-order", {1, 2}));
  std::set<uint64_t> seen;
  for (uint64_t seed : {0, 1})
    for (const char* purpose : {"episode-order", "shuffle", "beta-mix"})
      for (uint64_t i : {0, 1, 2}) {
        seen.insert(DeriveSeed(seed, purpose, {i}));
        seen.insert(DeriveSeed(seed, purpose, {i, 0}));
      }
  EXPECT_EQ(seen.size(), 2u * 3u * 3u * 2u);  // no two (seed, purpose, indices) share a stream
  // Index order matters: (1, 2) and (2, 1) are different iterations/actors.
  EXPECT_NE(DeriveSeed(3, "x", {1, 2}), DeriveSeed(3, "x", {2, 1}));
}

TEST(Progress, IntoALogALineEveryTenthNotEveryHalfSecond) {
  // ctest runs each test with stderr on a pipe: the log mode.
  if (isatty(STDERR_FILENO)) GTEST_SKIP() << "stderr is a terminal";
  testing::internal::CaptureStderr();
  Progress p("work", 100, "items");
  for (int i = 0; i < 100; ++i) p.Add();
  p.Finish();
  const std::string out = testing::internal::GetCapturedStderr();
  size_t lines = 0;
  for (char c : out) lines += c == '\n';
  EXPECT_EQ(lines, 11u) << out;  // 10%, 20%, ..., 100%, and the final line
  EXPECT_NE(out.find("work: 10/100 items (10.0%)"), std::string::npos) << out;
  EXPECT_NE(out.find("work: 100/100 items (100.0%)"), std::string::npos) << out;
}

TEST(Text, Utf8ChecksAndPrintableEscapes) {
  EXPECT_TRUE(IsValidUtf8("plain and \xc3\xa9"));
  EXPECT_FALSE(IsValidUtf8("bad \xff"));
  EXPECT_FALSE(IsValidUtf8("\xed\xa0\x80"));  // a UTF-16 surrogate encoded
  EXPECT_EQ(Printable("a\xff"
                      "b\nc"),
            "a\\xffb\\x0ac");
  EXPECT_EQ(Printable("abcdef", 3), "abc...");
  EXPECT_TRUE(IsValidUtf8(Printable(std::string("\xe2\x82\xac\xe2\x82", 5), 4)));  // a cut character escaped
  EXPECT_EQ(CheckText("name", "ok", 8), "");
  EXPECT_EQ(CheckText("name", "too long", 3), "name of 8 bytes is longer than 3");
  EXPECT_EQ(CheckText("split", "v\xffl", 8), "split 'v\\xffl' is not valid UTF-8 (byte 1: 0xff)");
}

TEST(FailPoint, FailsTheFirstNCalls) {
  ArmFailPoint("x.write", 2);
  EXPECT_TRUE(FailPoint("x.write"));
  EXPECT_FALSE(FailPoint("y.write"));
  EXPECT_TRUE(FailPoint("x.write"));
  EXPECT_FALSE(FailPoint("x.write"));
  ArmFailPoint("", 0);
  EXPECT_FALSE(FailPoint("x.write"));
}

TEST(RandomId, TwoIdsDiffer) {
  const uint64_t a = RandomId(), b = RandomId();
  EXPECT_NE(a, 0u);
  EXPECT_NE(a, b);  // 2^-64 chance of a false failure
}

// Runs `body` in a child with LAW_CRASH_AT=`plan`; returns its wait status.
int RunChild(const char* plan, void (*body)()) {
  pid_t pid = fork();
  if (pid == 0) {
    setenv("LAW_CRASH_AT", plan, 1);
    body();
    _exit(3);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

TEST(CrashPoint, KillsAtTheChosenHitOnly) {
  auto body = [] {
    CrashPoint("store.append");
    CrashPoint("other");
    CrashPoint("store.append");
    _exit(4);  // not reached when the plan is store.append:2
  };
  int st = RunChild("store.append:2", body);
  ASSERT_TRUE(WIFSIGNALED(st));
  EXPECT_EQ(WTERMSIG(st), SIGKILL);
  st = RunChild("store.append:3", body);  // never reached a third time
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 4);
  st = RunChild("other", body);
  ASSERT_TRUE(WIFSIGNALED(st));
}

// A child with LAW_DELAY_AT=`plan` reaches "slow" 3 times and "fast" once; its
// exit code is the elapsed milliseconds / 10 (a sleep is a lower bound only).
int DelayChildTensOfMs(const char* plan) {
  pid_t pid = fork();
  if (pid == 0) {
    setenv("LAW_DELAY_AT", plan, 1);
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 3; ++i) DelayPoint("slow");
    DelayPoint("fast");
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
    _exit(static_cast<int>(std::min<long long>(ms / 10, 250)));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(DelayPoint, SleepsAtTheNamedPointEachTime) {
  EXPECT_GE(DelayChildTensOfMs("slow:200"), 60);  // 3 x 200 ms, "fast" not delayed
  EXPECT_LT(DelayChildTensOfMs("fast:5"), 20);    // only the one "fast": 5 ms
  EXPECT_GE(DelayChildTensOfMs("fast:300"), 30);
}

}  // namespace
}  // namespace law::core
