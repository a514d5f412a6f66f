// The HTTP listener's thread pool (server/src/http/elastic_pool.h): a job
// that finds every thread busy gets a new one, up to the cap; beyond the
// cap jobs wait; shutdown runs what is queued and joins. Deterministic:
// jobs block on a latch the test opens, never on time.

#include "http/elastic_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>

namespace d2delta::server::http {
namespace {

class Latch {
 public:
  void Open() {
    std::lock_guard<std::mutex> lock(mu_);
    open_ = true;
    cv_.notify_all();
  }
  void Wait() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return open_; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool open_ = false;
};

// Counts jobs that have started, and lets the test wait for a count.
class Started {
 public:
  void Add() {
    std::lock_guard<std::mutex> lock(mu_);
    ++n_;
    cv_.notify_all();
  }
  void WaitFor(int n) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return n_ >= n; });
  }
  int count() {
    std::lock_guard<std::mutex> lock(mu_);
    return n_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int n_ = 0;
};

TEST(ElasticPoolTest, AJobFindingEveryThreadBusyGetsANewOne) {
  ElasticPool pool(2, 16);
  Latch release;
  Started started;
  // Ten blocked jobs (idle keep-alive connections, streams)...
  for (int i = 0; i < 10; ++i) {
    pool.enqueue([&] {
      started.Add();
      release.Wait();
    });
  }
  started.WaitFor(10);
  // ...and one more (a Stop) still runs while they block.
  Latch stop_ran;
  pool.enqueue([&] { stop_ran.Open(); });
  stop_ran.Wait();
  EXPECT_LE(pool.threads(), 16u);
  EXPECT_GE(pool.threads(), 11u);
  release.Open();
  pool.shutdown();
}

TEST(ElasticPoolTest, BeyondTheCapJobsWaitAndShutdownRunsThem) {
  ElasticPool pool(1, 3);
  Latch release;
  Started started;
  std::atomic<int> done{0};
  for (int i = 0; i < 5; ++i) {
    pool.enqueue([&] {
      started.Add();
      release.Wait();
      ++done;
    });
  }
  started.WaitFor(3);
  EXPECT_EQ(pool.threads(), 3u);
  EXPECT_EQ(started.count(), 3);  // two wait for a thread
  release.Open();
  pool.shutdown();
  EXPECT_EQ(done.load(), 5);
}

}  // namespace
}  // namespace d2delta::server::http
