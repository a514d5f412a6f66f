#include "d2delta/core/lease.h"

#include <random>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/util/error_info.h"

namespace d2delta::core {

LeaseManager::LeaseManager(const Clock* clock,
                           std::function<void(int64_t, uint64_t)> on_change)
    : clock_(clock), on_change_(std::move(on_change)) {}

bool LeaseManager::LiveLocked() const {
  return lease_.has_value() && clock_->NowNs() <= lease_->expires_ns;
}

absl::Status LeaseManager::NotHeldLocked(const std::string& lease_id) const {
  for (const auto& [id, by] : taken_) {
    if (id == lease_id) {
      return util::Error(
          absl::FailedPreconditionError(absl::StrCat(
              "lease '", lease_id, "' was taken over by '", by,
              "'; its motion was stopped: acquire the lease again once it is "
              "released")),
          util::kReasonLeaseTaken, {{util::kMetaHolder, by}});
    }
  }
  if (lease_id.empty()) {
    const bool live = LiveLocked();
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "lease_id is empty: this call needs the lease; ",
            live ? absl::StrCat("the lease is held by '", lease_->holder, "'")
                 : std::string("no lease is held: acquire one"))),
        util::kReasonLeaseRequired,
        {{util::kMetaHolder, live ? lease_->holder : std::string()}},
        "lease_id");
  }
  if (LiveLocked()) {
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           "lease '", lease_id,
                           "' is not the live lease; the lease is held by '",
                           lease_->holder, "'")),
                       util::kReasonLeaseHeld,
                       {{util::kMetaHolder, lease_->holder}});
  }
  if (lease_.has_value() && lease_->lease_id == lease_id) {
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           "lease '", lease_id, "' of '", lease_->holder,
                           "' lapsed (no heartbeat within ",
                           static_cast<double>(lease_->ttl_ns) * 1e-9,
                           " s); acquire a new one")),
                       util::kReasonLeaseExpired,
                       {{util::kMetaHolder, lease_->holder}});
  }
  return util::WithErrorInfo(
      absl::FailedPreconditionError(absl::StrCat(
          "lease '", lease_id, "' is not held; no lease is held: acquire one")),
      util::kReasonLeaseRequired);
}

absl::Status LeaseManager::CheckRequest(const std::string& holder,
                                        int64_t ttl_ns) {
  if (holder.empty()) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError("holder must not be empty"),
        util::kReasonInvalidValue, "holder");
  }
  if (ttl_ns <= 0 || ttl_ns > kMaxTtlNs) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "ttl = ", static_cast<double>(ttl_ns) * 1e-9, " s must be in (0, ",
            static_cast<double>(kMaxTtlNs) * 1e-9, "] s")),
        util::kReasonInvalidValue, "ttl");
  }
  return absl::OkStatus();
}

LeaseInfo LeaseManager::GrantLocked(const std::string& holder, int64_t ttl_ns) {
  // Unguessable enough for a cell network: the id proves holding; who may
  // acquire at all is the caller's token's role (docs/security.md).
  std::random_device rd;
  LeaseInfo info;
  info.lease_id = absl::StrFormat("%016x%08x", (uint64_t{rd()} << 32) | rd(),
                                  static_cast<uint32_t>(++counter_));
  info.holder = holder;
  info.ttl_ns = ttl_ns;
  info.expires_ns = clock_->NowNs() + ttl_ns;
  info.generation = ++generation_;
  lease_ = info;
  on_change_(info.expires_ns, info.generation);
  return info;
}

absl::StatusOr<LeaseInfo> LeaseManager::Acquire(const std::string& holder,
                                                int64_t ttl_ns) {
  if (absl::Status s = CheckRequest(holder, ttl_ns); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  if (LiveLocked()) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "the lease is held by '", lease_->holder, "' for another ",
            static_cast<double>(lease_->expires_ns - clock_->NowNs()) * 1e-9,
            " s (unless renewed)")),
        util::kReasonLeaseHeld, {{util::kMetaHolder, lease_->holder}});
  }
  return GrantLocked(holder, ttl_ns);
}

absl::StatusOr<LeaseInfo> LeaseManager::TakeOver(const std::string& holder,
                                                 int64_t ttl_ns,
                                                 std::string* previous_holder) {
  if (absl::Status s = CheckRequest(holder, ttl_ns); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  previous_holder->clear();
  if (LiveLocked()) {
    *previous_holder = lease_->holder;
    taken_.emplace_back(lease_->lease_id, holder);
    if (taken_.size() > 16) taken_.pop_front();
  }
  return GrantLocked(holder, ttl_ns);
}

absl::StatusOr<LeaseInfo> LeaseManager::Renew(const std::string& lease_id) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!LiveLocked() || lease_->lease_id != lease_id) {
    return NotHeldLocked(lease_id);
  }
  lease_->expires_ns = clock_->NowNs() + lease_->ttl_ns;
  on_change_(lease_->expires_ns, lease_->generation);
  return *lease_;
}

absl::Status LeaseManager::Release(const std::string& lease_id) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!LiveLocked() || lease_->lease_id != lease_id) {
    return NotHeldLocked(lease_id);
  }
  lease_.reset();
  // "Now" as the deadline: a running motion stops, a waiting one is
  // rejected; the next Acquire sets a fresh deadline.
  on_change_(clock_->NowNs(), ++generation_);
  return absl::OkStatus();
}

absl::Status LeaseManager::Check(const std::string& lease_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (LiveLocked() && lease_->lease_id == lease_id) return absl::OkStatus();
  return NotHeldLocked(lease_id);
}

uint64_t LeaseManager::generation() const {
  std::lock_guard<std::mutex> lock(mu_);
  return generation_;
}

std::optional<LeaseInfo> LeaseManager::Current() const {
  std::lock_guard<std::mutex> lock(mu_);
  if (!LiveLocked()) return std::nullopt;
  return lease_;
}

}  // namespace d2delta::core
