#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "common/core/fileio.h"
#include "common/monitor/metrics_log.h"
#include "common/monitor/prometheus_exporter.h"

namespace law::monitor {
namespace {

namespace fs = std::filesystem;
using core::Status;
using namespace std::chrono_literals;

std::string TempDir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::temp_directory_path() /
                 fmt::format("law_monitor_{}_{}_{}", ::getpid(), info->test_suite_name(), info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Waits (up to 10 s, for a loaded machine) until `n` reaches `at_least`.
bool WaitFor(const std::atomic<int>& n, int at_least) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (n.load() < at_least && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(2ms);
  return n.load() >= at_least;
}

double Now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// ---- MetricsLog ----

TEST(MetricsLog, WritesOneObjectPerPeriodWithTimeAndMemoryAndAFinalLine) {
  const std::string path = TempDir() + "/metrics/learner.jsonl";  // the directory is created
  std::atomic<int> calls{0};
  const double before = Now();
  auto log = MetricsLog::Start(
      path,
      [&] {
        return nlohmann::json{{"process", "learner"}, {"n", calls++}};
      },
      20ms);
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  ASSERT_TRUE(WaitFor(calls, 5));
  ASSERT_TRUE((*log)->Stop().ok());
  const double after = Now();
  const int written = (*log)->lines_written();
  EXPECT_GE(written, 6);  // 5 periods and the final line
  EXPECT_LE(written, (after - before) / 0.020 + 2) << "more lines than periods";

  auto lines = ReadJsonLines(path);
  ASSERT_TRUE(lines.ok()) << lines.status().ToString();
  ASSERT_EQ(static_cast<int>(lines->size()), written);
  double last_t = before;
  for (size_t i = 0; i < lines->size(); ++i) {
    const auto& j = (*lines)[i];
    EXPECT_EQ(j["process"], "learner");
    EXPECT_EQ(j["n"].get<int>(), static_cast<int>(i));
    const double t = j["t"].get<double>();
    EXPECT_GE(t, last_t);
    EXPECT_LE(t, after);
    last_t = t;
    EXPECT_GT(j["rss_mb"].get<double>(), 1.0);  // a gtest binary holds more than 1 MiB
    EXPECT_LT(j["rss_mb"].get<double>(), 10000.0);
  }
  EXPECT_EQ(calls.load(), written);
  EXPECT_TRUE((*log)->Stop().ok());  // idempotent, nothing more written
  EXPECT_EQ((*log)->lines_written(), written);
}

TEST(MetricsLog, ResumedProcessAppendsAndCutsATornLastLine) {
  const std::string path = TempDir() + "/actor-1.jsonl";
  WriteText(path, "{\"n\":100}\n{\"n\":101}\n{\"n\":10");  // killed mid-write
  {
    auto log = MetricsLog::Start(
        path,
        [] {
          return nlohmann::json{{"n", 7}};
        },
        1h);
    ASSERT_TRUE(log.ok()) << log.status().ToString();
  }  // the destructor writes the final line
  auto lines = ReadJsonLines(path);
  ASSERT_TRUE(lines.ok()) << lines.status().ToString();
  ASSERT_EQ(lines->size(), 3u);
  EXPECT_EQ((*lines)[0]["n"], 100);
  EXPECT_EQ((*lines)[1]["n"], 101);
  EXPECT_EQ((*lines)[2]["n"], 7);
}

TEST(MetricsLog, AFileWithoutAnyNewlineIsCutToEmpty) {
  const std::string path = TempDir() + "/m.jsonl";
  WriteText(path, "{\"n\":");
  ASSERT_TRUE(MetricsLog::Start(
                  path,
                  [] {
                    return nlohmann::json{{"n", 1}};
                  },
                  1h)
                  .ok());
  auto lines = ReadJsonLines(path);
  ASSERT_TRUE(lines.ok());
  ASSERT_EQ(lines->size(), 1u);
  EXPECT_EQ((*lines)[0]["n"], 1);
}

TEST(MetricsLog, AnUnopenablePathIsAnErrorNamingIt) {
  auto log = MetricsLog::Start("/dev/null/run/metrics/learner.jsonl", [] { return nlohmann::json::object(); });
  ASSERT_FALSE(log.ok());
  EXPECT_NE(log.status().message().find("/dev/null/run/metrics"), std::string::npos) << log.status().ToString();
  const std::string dir = TempDir();
  auto on_dir = MetricsLog::Start(dir, [] { return nlohmann::json::object(); });
  ASSERT_FALSE(on_dir.ok());
  EXPECT_NE(on_dir.status().message().find(dir), std::string::npos) << on_dir.status().ToString();
}

TEST(MetricsLog, AFailedWriteIsReturnedByStopAndTheLogKeepsRunning) {
  std::atomic<int> calls{0};
  auto log = MetricsLog::Start(
      "/dev/full",
      [&] {
        return nlohmann::json{{"n", calls++}};
      },
      10ms);
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  ASSERT_TRUE(WaitFor(calls, 3));  // it goes on sampling after the first failure
  const Status st = (*log)->Stop();
  EXPECT_EQ(st.code(), core::StatusCode::kIoError);
  EXPECT_NE(st.message().find("/dev/full"), std::string::npos) << st.ToString();
  EXPECT_EQ((*log)->lines_written(), 0);
}

TEST(MetricsLog, ASamplerThatThrowsOrReturnsANonObjectIsReportedAndSkipped) {
  const std::string path = TempDir() + "/m.jsonl";
  std::atomic<int> calls{0};
  auto log = MetricsLog::Start(
      path,
      [&]() -> nlohmann::json {
        const int n = calls++;
        if (n == 0) throw std::runtime_error("counter not ready");
        if (n == 1) return nlohmann::json::array({1, 2});
        return nlohmann::json{{"n", n}};
      },
      10ms);
  ASSERT_TRUE(log.ok());
  ASSERT_TRUE(WaitFor(calls, 4));
  const Status st = (*log)->Stop();
  EXPECT_NE(st.message().find("counter not ready"), std::string::npos) << st.ToString();
  auto lines = ReadJsonLines(path);
  ASSERT_TRUE(lines.ok());
  ASSERT_EQ(static_cast<int>(lines->size()), calls.load() - 2);
  EXPECT_EQ((*lines)[0]["n"], 2);
}

TEST(MetricsLog, ResidentMemoryGrowsWithTouchedMemory) {
  const double before = ResidentMemoryMb();
  std::vector<char> block(64 << 20, 1);  // 64 MiB, touched
  const double after = ResidentMemoryMb();
  EXPECT_GT(after - before, 50.0) << before << " -> " << after << " " << static_cast<int>(block[12345]);
}

// ---- ReadJsonLines ----

TEST(ReadJsonLines, AMalformedLineIsAnErrorNamingFileAndLine) {
  const std::string path = TempDir() + "/m.jsonl";
  WriteText(path, "{\"a\":1}\n\n{\"a\":2,}\n{\"a\":3}\n");
  auto lines = ReadJsonLines(path);
  ASSERT_FALSE(lines.ok());
  EXPECT_EQ(lines.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(lines.status().message().find(path + ":3:"), std::string::npos) << lines.status().ToString();

  WriteText(path, "{\"a\":1}\n[1,2]\n");
  auto array = ReadJsonLines(path);
  ASSERT_FALSE(array.ok());
  EXPECT_NE(array.status().message().find(path + ":2: a array"), std::string::npos) << array.status().ToString();

  EXPECT_EQ(ReadJsonLines(TempDir() + "/missing.jsonl").status().code(), core::StatusCode::kNotFound);
}

TEST(ReadJsonLines, ALastLineWithoutNewlineIsKeptWhenCompleteAndSkippedWhenTorn) {
  const std::string path = TempDir() + "/m.jsonl";
  bool skipped = true;
  WriteText(path, "{\"a\":1}\n{\"a\":2}");
  auto complete = ReadJsonLines(path, &skipped);
  ASSERT_TRUE(complete.ok());
  EXPECT_EQ(complete->size(), 2u);
  EXPECT_FALSE(skipped);
  WriteText(path, "{\"a\":1}\n{\"a\":");
  auto torn = ReadJsonLines(path, &skipped);
  ASSERT_TRUE(torn.ok());
  EXPECT_EQ(torn->size(), 1u);
  EXPECT_TRUE(skipped);
}

// ---- PrometheusExporter ----

// The body of GET http://127.0.0.1:PORT/PATH (HTTP/1.0, the server closes), or "" on failure.
std::string HttpGet(int port, const std::string& path = "/metrics") {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return "";
  }
  const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  if (::write(fd, request.data(), request.size()) != static_cast<ssize_t>(request.size())) {
    ::close(fd);
    return "";
  }
  std::string response;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof(buf))) > 0;) response.append(buf, static_cast<size_t>(n));
  ::close(fd);
  const size_t body = response.find("\r\n\r\n");
  return body == std::string::npos ? "" : response.substr(body + 4);
}

std::unique_ptr<PrometheusExporter> StartExporter() {
  auto e = PrometheusExporter::Start("127.0.0.1:0");
  EXPECT_TRUE(e.ok()) << e.status().ToString();
  if (!e.ok()) return nullptr;
  EXPECT_GT((*e)->port(), 0);
  return std::move(e).value();
}

TEST(PrometheusExporter, ServesGaugesWithLabelsOverHttp) {
  auto e = StartExporter();
  ASSERT_TRUE(e);
  ASSERT_TRUE(e->SetGauge("law_actor_steps_per_s", "steps per second", {{"actor", "3"}}, 12.5).ok());
  ASSERT_TRUE(e->SetGauge("law_actor_steps_per_s", "steps per second", {{"actor", "4"}}, 1).ok());
  ASSERT_TRUE(e->SetGauge("law_beta", "expert mixing", {}, 0.75).ok());
  ASSERT_TRUE(e->SetGauge("law_beta", "expert mixing", {}, 0.5).ok());  // the latest value wins
  const std::string body = HttpGet(e->port());
  EXPECT_NE(body.find("# HELP law_actor_steps_per_s steps per second"), std::string::npos) << body;
  EXPECT_NE(body.find("# TYPE law_actor_steps_per_s gauge"), std::string::npos) << body;
  EXPECT_NE(body.find("law_actor_steps_per_s{actor=\"3\"} 12.5\n"), std::string::npos) << body;
  EXPECT_NE(body.find("law_actor_steps_per_s{actor=\"4\"} 1\n"), std::string::npos) << body;
  EXPECT_NE(body.find("law_beta 0.5\n"), std::string::npos) << body;
  EXPECT_EQ(body.find("law_beta 0.75"), std::string::npos) << body;
}

TEST(PrometheusExporter, CountersOnlyGoUp) {
  auto e = StartExporter();
  ASSERT_TRUE(e);
  ASSERT_TRUE(e->SetCounter("law_stored_total", "trajectories stored", {}, 5).ok());
  ASSERT_TRUE(e->SetCounter("law_stored_total", "trajectories stored", {}, 7).ok());
  const Status down = e->SetCounter("law_stored_total", "", {}, 3);
  EXPECT_EQ(down.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(down.message().find("law_stored_total"), std::string::npos);
  ASSERT_TRUE(e->IncrementCounter("law_stored_total", "", {}, 2).ok());
  EXPECT_FALSE(e->IncrementCounter("law_stored_total", "", {}, -1).ok());
  const std::string body = HttpGet(e->port());
  EXPECT_NE(body.find("# TYPE law_stored_total counter"), std::string::npos) << body;
  EXPECT_NE(body.find("law_stored_total 9\n"), std::string::npos) << body;
}

TEST(PrometheusExporter, BadNamesAndKindConflictsAreErrorsNamingTheMetric) {
  auto e = StartExporter();
  ASSERT_TRUE(e);
  for (const std::string bad : {"steps_per_s", "law_steps-per-s", "law_ steps"}) {
    const Status s = e->SetGauge(bad, "", {}, 1);
    EXPECT_EQ(s.code(), core::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find(bad), std::string::npos) << s.ToString();
  }
  const Status label = e->SetGauge("law_x", "", {{"actor-id", "1"}}, 1);
  EXPECT_NE(label.message().find("'actor-id'"), std::string::npos) << label.ToString();
  ASSERT_TRUE(e->SetGauge("law_loss", "", {}, 1).ok());
  const Status kind = e->IncrementCounter("law_loss", "", {});
  EXPECT_NE(kind.message().find("'law_loss' is already a gauge"), std::string::npos) << kind.ToString();
}

TEST(PrometheusExporter, AnAddressInUseIsAnErrorNamingIt) {
  auto first = StartExporter();
  ASSERT_TRUE(first);
  const std::string bind = fmt::format("127.0.0.1:{}", first->port());
  auto second = PrometheusExporter::Start(bind);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), core::StatusCode::kUnavailable);
  EXPECT_NE(second.status().message().find("'" + bind + "'"), std::string::npos) << second.status().ToString();
  EXPECT_FALSE(PrometheusExporter::Start("not-an-address").ok());
}

// ---- FlattenMetrics ----

TEST(FlattenMetrics, TopLevelNumbersAndPerActorObjectsBecomeGauges) {
  const auto metrics = nlohmann::json::parse(R"({
    "t": 1700000000.5, "rss_mb": 812.25, "process": "learner", "iteration": 3, "beta": 0.5,
    "phase": "train", "loss": null, "lag_mean": 1.5, "done": true,
    "actors": {"3": {"steps_per_s": 12, "outbox": 2}, "10": {"steps_per_s": 7.5, "note": "x"}},
    "histogram": [1, 2], "share-render": 0.25
  })");
  const std::vector<GaugeSample> want = {
      {"law_actor_outbox", {{"actor", "3"}}, 2},
      {"law_actor_steps_per_s", {{"actor", "10"}}, 7.5},
      {"law_actor_steps_per_s", {{"actor", "3"}}, 12},
      {"law_beta", {}, 0.5},
      {"law_done", {}, 1},
      {"law_iteration", {}, 3},
      {"law_lag_mean", {}, 1.5},
      {"law_rss_mb", {}, 812.25},
      {"law_share_render", {}, 0.25},
  };
  EXPECT_EQ(FlattenMetrics(metrics), want);
  EXPECT_TRUE(FlattenMetrics(nlohmann::json::array({1})).empty());
}

TEST(FlattenMetrics, ExportMetricsFeedsTheSameObjectToTheExporter) {
  auto e = StartExporter();
  ASSERT_TRUE(e);
  ASSERT_TRUE(ExportMetrics(*e, {{"iteration", 4}, {"actors", {{"2", {{"lag_mean", 0.25}}}}}}).ok());
  const std::string body = HttpGet(e->port());
  EXPECT_NE(body.find("law_iteration 4\n"), std::string::npos) << body;
  EXPECT_NE(body.find("law_actor_lag_mean{actor=\"2\"} 0.25\n"), std::string::npos) << body;
}

}  // namespace
}  // namespace law::monitor
