#ifndef D2DELTA_SERVER_SRC_HTTP_ELASTIC_POOL_H_
#define D2DELTA_SERVER_SRC_HTTP_ELASTIC_POOL_H_

// Internal: the HTTP listener's threads. cpp-httplib runs each connection
// on one pool thread for as long as it is kept alive, and a server stream
// holds its thread for the stream's life; a fixed pool of eight (its
// default) would let eight idle browser connections stall a Stop. This
// pool starts with a few threads and adds one whenever a connection finds
// none idle, up to `max_threads`; only beyond that do connections wait.

#include <httplib.h>

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace d2delta::server::http {

class ElasticPool final : public httplib::TaskQueue {
 public:
  ElasticPool(size_t initial_threads, size_t max_threads);
  ~ElasticPool() override;

  void enqueue(std::function<void()> fn) override;
  /// Lets the queued jobs run, then joins every thread.
  void shutdown() override;

  /// Threads started so far (tests, metrics).
  size_t threads() const;

 private:
  void Work();

  const size_t max_threads_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;  // guarded by mu_
  std::vector<std::thread> threads_;        // guarded by mu_
  size_t idle_ = 0;                         // guarded by mu_
  bool shutdown_ = false;                   // guarded by mu_
};

}  // namespace d2delta::server::http

#endif  // D2DELTA_SERVER_SRC_HTTP_ELASTIC_POOL_H_
