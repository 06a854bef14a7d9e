// A mutex that clang's thread-safety analysis understands (-Wthread-safety):
// members say which lock guards them (LAW_GUARDED_BY(mu_)), functions which
// lock they need (LAW_REQUIRES(mu_)) or must not hold (LAW_EXCLUDES(mu_)), and
// the clang build (scripts/fuzz.sh, tests/fuzz) checks every such claim at
// compile time. With GCC the annotations compile to nothing.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>

#if defined(__clang__)
#define LAW_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define LAW_THREAD_ANNOTATION(x)
#endif

#define LAW_CAPABILITY(x) LAW_THREAD_ANNOTATION(capability(x))
#define LAW_SCOPED_CAPABILITY LAW_THREAD_ANNOTATION(scoped_lockable)
#define LAW_GUARDED_BY(x) LAW_THREAD_ANNOTATION(guarded_by(x))
#define LAW_PT_GUARDED_BY(x) LAW_THREAD_ANNOTATION(pt_guarded_by(x))
#define LAW_REQUIRES(...) LAW_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
#define LAW_EXCLUDES(...) LAW_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
#define LAW_ACQUIRE(...) LAW_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define LAW_RELEASE(...) LAW_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
#define LAW_NO_THREAD_SAFETY_ANALYSIS LAW_THREAD_ANNOTATION(no_thread_safety_analysis)

namespace law::core {

class LAW_CAPABILITY("mutex") Mutex {
 public:
  void Lock() LAW_ACQUIRE() { mu_.lock(); }
  void Unlock() LAW_RELEASE() { mu_.unlock(); }
  // For std::condition_variable_any (CondVar); the analysis sees Lock/Unlock.
  void lock() LAW_ACQUIRE() { mu_.lock(); }
  void unlock() LAW_RELEASE() { mu_.unlock(); }

 private:
  std::mutex mu_;
};

// Holds `mu` for its scope.
class LAW_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& mu) LAW_ACQUIRE(mu) : mu_(mu) { mu_.Lock(); }
  ~MutexLock() LAW_RELEASE() { mu_.Unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex& mu_;
};

// A condition variable waited on with a core::Mutex held (the wait releases
// and retakes it, as std::condition_variable does).
class CondVar {
 public:
  template <class Rep, class Period>
  void WaitFor(Mutex& mu, std::chrono::duration<Rep, Period> d) LAW_REQUIRES(mu) {
    cv_.wait_for(mu, d);
  }
  void Wait(Mutex& mu) LAW_REQUIRES(mu) { cv_.wait(mu); }
  void NotifyAll() { cv_.notify_all(); }
  void NotifyOne() { cv_.notify_one(); }

 private:
  std::condition_variable_any cv_;
};

}  // namespace law::core
