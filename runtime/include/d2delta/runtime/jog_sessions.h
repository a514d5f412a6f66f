#ifndef D2DELTA_RUNTIME_JOG_SESSIONS_H_
#define D2DELTA_RUNTIME_JOG_SESSIONS_H_

/// @file
/// The jog sessions that clients drive with unary calls (StartJog,
/// UpdateJog, EndJog): what the streaming Jog call keeps for the length of
/// its stream, kept here between calls. The jog itself is the same
/// core::JogSession, so the deadman, the limits and the edge holding are the
/// streaming jog's.

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/frames.h"
#include "d2delta/core/jog.h"

namespace d2delta::runtime {

struct JogSessionEntry {
  std::shared_ptr<core::JogSession> jog;
  /// The lease it was started under (every call must carry it).
  std::string lease_id;
  /// Cartesian axes are this frame's.
  core::WorkFrame frame;
  int64_t start_ns = 0;
  /// Commands so far (the first is StartJog's).
  int64_t commands = 1;
};

class JogSessions {
 public:
  /// Sessions kept after they ended, so that a late EndJog still finds its
  /// summary (only one jog runs at a time).
  static constexpr size_t kKept = 8;

  void Add(JogSessionEntry entry);
  /// The session `jog_id` with one more command counted (UpdateJog), or
  /// NOT_FOUND (UNKNOWN_ID).
  absl::StatusOr<JogSessionEntry> CountCommand(uint64_t jog_id);
  /// The session `jog_id`, or NOT_FOUND (UNKNOWN_ID).
  absl::StatusOr<JogSessionEntry> Find(uint64_t jog_id) const;

 private:
  mutable std::mutex mu_;
  std::deque<JogSessionEntry> entries_;  // oldest first
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_JOG_SESSIONS_H_
