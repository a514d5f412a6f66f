#ifndef D2DELTA_SERVER_STREAM_BUDGET_H_
#define D2DELTA_SERVER_STREAM_BUDGET_H_

/// @file
/// Bounds on the streaming calls open at once, per client and in all
/// (config limits.max_streams_per_client / max_streams_total), so that no
/// client can exhaust the server's threads or memory by opening streams.

#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"

namespace d2delta::server {

class StreamBudget {
 public:
  /// One open stream; gives its place back when destroyed. Movable.
  class Ticket {
   public:
    Ticket() = default;
    Ticket(Ticket&& other) noexcept { *this = std::move(other); }
    Ticket& operator=(Ticket&& other) noexcept;
    Ticket(const Ticket&) = delete;
    Ticket& operator=(const Ticket&) = delete;
    ~Ticket() { Release(); }

   private:
    friend class StreamBudget;
    Ticket(StreamBudget* budget, std::string client)
        : budget_(budget), client_(std::move(client)) {}
    void Release();
    StreamBudget* budget_ = nullptr;
    std::string client_;
  };

  /// @pre per_client > 0, total > 0.
  StreamBudget(int per_client, int total)
      : per_client_(per_client), total_(total) {}

  /// A place for one more stream of `client` (a caller's name or address).
  /// @return RESOURCE_EXHAUSTED naming the client, the limit and its config
  /// key when the client or the server is at its limit.
  absl::StatusOr<Ticket> Acquire(const std::string& client);

  int open() const;
  int open(const std::string& client) const;

 private:
  void Give(const std::string& client);

  const int per_client_;
  const int total_;
  mutable absl::Mutex mu_;
  int open_ ABSL_GUARDED_BY(mu_) = 0;
  absl::flat_hash_map<std::string, int> by_client_ ABSL_GUARDED_BY(mu_);
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_STREAM_BUDGET_H_
