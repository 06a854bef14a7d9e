// A fixed pool of worker threads that runs a parallel-for over [0, n) and
// blocks until every index is done. Used by VecEnv to step K simulators.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace law::core {

class ThreadPool {
 public:
  // `threads` = 0 means hardware_concurrency(). One thread runs inline (no workers).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return num_threads_; }
  // Calls fn(i) for every i in [0, n), spread over the pool; returns when all are done.
  // An exception that fn throws on any thread is caught there (a worker never
  // dies of it), the remaining indices still run, and the first one is
  // rethrown here, on the calling thread. Not reentrant: one ParallelFor at a
  // time per pool.
  void ParallelFor(int n, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  void RunChunk();

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable work_cv_;
  std::condition_variable done_cv_;
  // State below is protected by mu_.
  const std::function<void(int)>* fn_ = nullptr;
  int n_ = 0;
  int next_ = 0;
  int pending_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;  // the first exception of the running ParallelFor
};

}  // namespace law::core
