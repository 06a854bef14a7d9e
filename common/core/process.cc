#include "common/core/process.h"

#include <dlfcn.h>
#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>

namespace law::core {

void TuneProcessForPolicy() {
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  SetBlasThreads(1);
}

bool SetBlasThreads(int threads) {
  // Looked up at run time: OpenBLAS is whichever BLAS the system's alternatives
  // chose, loaded as a dependency of LibTorch, not something this library links.
  using SetThreads = void (*)(int);
  auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (!set) return false;
  set(threads);
  return true;
}

void UsePassiveOpenMp(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  execv("/proc/self/exe", argv);  // returns only on failure: then go on as we are
}

namespace {
std::atomic<int> g_signals{0};
void OnStopSignal(int) {
  if (g_signals.fetch_add(1) >= 1) _exit(130);
}
}  // namespace

void InstallStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() { return g_signals.load() > 0; }

}  // namespace law::core
