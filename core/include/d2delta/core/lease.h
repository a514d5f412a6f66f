#ifndef D2DELTA_CORE_LEASE_H_
#define D2DELTA_CORE_LEASE_H_

/// @file
/// The motion lease: one operator at a time may change the robot's motion.
/// A lease is acquired with a time to live, kept alive by renewing it
/// (heartbeat) and released; if it lapses, `on_deadline` has already told
/// the controller the time after which it must stop (so the lapse is acted
/// on by the loop within one cycle, not when someone next asks).

#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/clock.h"

namespace d2delta::core {

struct LeaseInfo {
  std::string lease_id;  ///< Opaque token; proves holding.
  std::string holder;    ///< Who holds it (free text, for humans).
  int64_t expires_ns = 0;
  int64_t ttl_ns = 0;
  /// Changes on every acquire and release (never reused): a motion started
  /// under one generation must not continue under another.
  uint64_t generation = 0;
};

class LeaseManager {
 public:
  /// @param on_change receives the expiry time and the generation after
  ///   every change (after a release: the release time, i.e. "stop now",
  ///   and a fresh generation). @pre clock outlives this.
  LeaseManager(
      const Clock* clock,
      std::function<void(int64_t deadline_ns, uint64_t generation)> on_change);
  /// Longest time to live a lease may ask for (a dead client must lapse).
  static constexpr int64_t kMaxTtlNs = 60'000'000'000;

  /// @return INVALID_ARGUMENT for an empty holder or a ttl outside
  ///   (0, kMaxTtlNs];
  ///   FAILED_PRECONDITION naming the current holder while a live lease
  ///   exists (also for the same holder name: holding is proven by the id,
  ///   so a client renews with its id rather than acquiring again).
  absl::StatusOr<LeaseInfo> Acquire(const std::string& holder, int64_t ttl_ns);
  /// Takes the lease from its holder, if one holds it (an admin's call): a
  /// new lease for `holder` and a new generation, so the old holder's
  /// motion stops; the old lease id is remembered (the last 16), and a call
  /// with it is told LEASE_TAKEN naming `holder`. Without a live lease, as
  /// Acquire. `*previous_holder`: who held it ("" if nobody).
  /// @return INVALID_ARGUMENT as Acquire.
  absl::StatusOr<LeaseInfo> TakeOver(const std::string& holder, int64_t ttl_ns,
                                     std::string* previous_holder);
  /// What Acquire and TakeOver refuse before anything else: INVALID_ARGUMENT
  /// for an empty holder or a ttl outside (0, kMaxTtlNs].
  static absl::Status CheckRequest(const std::string& holder, int64_t ttl_ns);
  /// Extends the lease by its ttl from now. @return FAILED_PRECONDITION if
  ///   `lease_id` is not the live lease (lapsed, released or never held);
  ///   the message names the holder, if any.
  absl::StatusOr<LeaseInfo> Renew(const std::string& lease_id);
  /// Gives the lease up; a running motion is stopped. @return as Renew.
  absl::Status Release(const std::string& lease_id);
  /// OK when `lease_id` is the live lease. @return FAILED_PRECONDITION
  ///   naming the holder ("the lease is held by 'cell-hmi'") or saying that
  ///   none is held.
  absl::Status Check(const std::string& lease_id) const;
  /// The live lease, if any.
  std::optional<LeaseInfo> Current() const;
  /// Acquires plus releases so far (a lapsed lease is no change of its
  /// own: the next acquire is).
  uint64_t generation() const;

 private:
  bool LiveLocked() const;  // mu_ held
  absl::Status NotHeldLocked(const std::string& lease_id) const;
  LeaseInfo GrantLocked(const std::string& holder, int64_t ttl_ns);

  const Clock* clock_;
  std::function<void(int64_t, uint64_t)> on_change_;
  mutable std::mutex mu_;
  std::optional<LeaseInfo> lease_;
  uint64_t counter_ = 0;
  uint64_t generation_ = 0;
  // Lease ids taken over, and by whom (oldest first, at most 16).
  std::deque<std::pair<std::string, std::string>> taken_;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_LEASE_H_
