#ifndef D2DELTA_SERVER_REPLY_DELAYS_H_
#define D2DELTA_SERVER_REPLY_DELAYS_H_

/// @file
/// A test hook (DebugService.DelayReplies): the next answers of a method
/// are sent late, after the call took effect, as a slow network would
/// deliver them, so that tests can prove a retry finds the first call.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "absl/strings/string_view.h"

namespace d2delta::server {

class ReplyDelays {
 public:
  /// The next `count` answers of `method` wait `delay_ns`.
  void Set(const std::string& method, int64_t delay_ns, int count) {
    std::lock_guard<std::mutex> lock(mu_);
    if (count <= 0 || delay_ns <= 0) {
      delays_.erase(method);
    } else {
      delays_[method] = {delay_ns, count};
    }
  }
  /// How long this answer of `method` waits (0: not at all), counted.
  int64_t Take(absl::string_view method) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = delays_.find(std::string(method));
    if (it == delays_.end()) return 0;
    const int64_t delay = it->second.first;
    if (--it->second.second <= 0) delays_.erase(it);
    return delay;
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::pair<int64_t, int>> delays_;
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_REPLY_DELAYS_H_
