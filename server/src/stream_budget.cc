#include "d2delta/server/stream_budget.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"

namespace d2delta::server {

StreamBudget::Ticket& StreamBudget::Ticket::operator=(Ticket&& other) noexcept {
  if (this != &other) {
    Release();
    budget_ = std::exchange(other.budget_, nullptr);
    client_ = std::move(other.client_);
  }
  return *this;
}

void StreamBudget::Ticket::Release() {
  if (budget_ != nullptr) budget_->Give(client_);
  budget_ = nullptr;
}

absl::StatusOr<StreamBudget::Ticket> StreamBudget::Acquire(
    const std::string& client) {
  absl::MutexLock lock(&mu_);
  if (open_ >= total_) {
    return util::Error(absl::ResourceExhaustedError(
                           absl::StrCat("the server has ", open_,
                                        " streams open, its limit "
                                        "(limits.max_streams_total = ",
                                        total_, "): try again later")),
                       util::kReasonTooManyStreams,
                       {{util::kMetaLimit, absl::StrCat(total_)}});
  }
  int& mine = by_client_[client];
  if (mine >= per_client_) {
    return util::Error(absl::ResourceExhaustedError(
                           absl::StrCat(client, " has ", mine,
                                        " streams open, the limit per client "
                                        "(limits.max_streams_per_client = ",
                                        per_client_, "): close one first")),
                       util::kReasonTooManyStreams,
                       {{util::kMetaLimit, absl::StrCat(per_client_)}});
  }
  ++mine;
  ++open_;
  return Ticket(this, client);
}

void StreamBudget::Give(const std::string& client) {
  absl::MutexLock lock(&mu_);
  --open_;
  auto it = by_client_.find(client);
  if (it != by_client_.end() && --it->second == 0) by_client_.erase(it);
}

int StreamBudget::open() const {
  absl::MutexLock lock(&mu_);
  return open_;
}

int StreamBudget::open(const std::string& client) const {
  absl::MutexLock lock(&mu_);
  auto it = by_client_.find(client);
  return it == by_client_.end() ? 0 : it->second;
}

}  // namespace d2delta::server
