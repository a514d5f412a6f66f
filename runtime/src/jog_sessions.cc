#include "d2delta/runtime/jog_sessions.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"

namespace d2delta::runtime {
namespace {

absl::Status UnknownJog(uint64_t jog_id) {
  return util::Error(
      absl::NotFoundError(absl::StrCat(
          "jog_id ", jog_id, " is not a jog session of this server (it keeps ",
          JogSessions::kKept, "): StartJog first")),
      util::kReasonUnknownId, {{util::kMetaValue, absl::StrCat(jog_id)}},
      "jog_id");
}

}  // namespace

void JogSessions::Add(JogSessionEntry entry) {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.push_back(std::move(entry));
  while (entries_.size() > kKept) entries_.pop_front();
}

absl::StatusOr<JogSessionEntry> JogSessions::CountCommand(uint64_t jog_id) {
  std::lock_guard<std::mutex> lock(mu_);
  for (JogSessionEntry& e : entries_) {
    if (e.jog->id() == jog_id) {
      ++e.commands;
      return e;
    }
  }
  return UnknownJog(jog_id);
}

absl::StatusOr<JogSessionEntry> JogSessions::Find(uint64_t jog_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (const JogSessionEntry& e : entries_) {
    if (e.jog->id() == jog_id) return e;
  }
  return UnknownJog(jog_id);
}

}  // namespace d2delta::runtime
