#ifndef D2DELTA_RUNTIME_REQUEST_IDS_H_
#define D2DELTA_RUNTIME_REQUEST_IDS_H_

/// @file
/// Safe retries (AIP-155): a mutating call may carry a request_id; a retry
/// with the same id, from the same caller to the same method, gets the
/// first call's answer and nothing runs twice (a retried move never moves
/// again). The same id with a different request is refused
/// (REQUEST_ID_REUSED). Only calls that succeeded are remembered: a call
/// that failed had no effect and may run again. Remembered for `window_ns`
/// (default 10 min); the persisted methods' answers (calibration apply and
/// rollback, taught points, work frames, the tool offset) for
/// `persisted_window_ns` (default 24 h), also across a restart, in a file of
/// the state directory.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "absl/status/status.h"

namespace d2delta::runtime {

class RequestIds {
 public:
  struct Options {
    int64_t window_ns = 600'000'000'000;               ///< 10 min
    int64_t persisted_window_ns = 86'400'000'000'000;  ///< 24 h
    /// Most ids remembered (the oldest go first).
    size_t capacity = 10000;
    /// The file of the persisted answers; empty: kept in memory only.
    std::string path;
  };

  /// What Begin found for a call.
  enum class Found {
    kNew,       ///< Run it, then Finish (or Forget when it fails).
    kDone,      ///< The first call succeeded: answer with its response.
    kPending,   ///< The first call has not finished yet.
    kMismatch,  ///< The id came with a different request.
  };

  explicit RequestIds(Options options);

  /// Loads the persisted answers (a missing file is none). @return
  /// DATA_LOSS for a file that cannot be read.
  absl::Status Load(int64_t now_unix_ns);

  /// The key of a call: who, which method, which id.
  static std::string Key(const std::string& caller, const std::string& method,
                         const std::string& request_id);

  /// Looks `key` up; kNew marks it pending under `fingerprint` (a digest of
  /// the request without its request_id). kDone fills `*response` (the
  /// first call's serialized response).
  Found Begin(const std::string& key, const std::string& fingerprint,
              bool persisted, int64_t now_unix_ns, std::string* response);
  /// The call that Begin found new succeeded with `response` (serialized).
  /// @return the persisted file's write error (the answer is kept in memory
  ///   anyway).
  absl::Status Finish(const std::string& key, std::string response);
  /// The call that Begin found new failed: a retry may run it again.
  void Forget(const std::string& key);

  size_t size() const;

 private:
  struct Entry {
    std::string fingerprint;
    std::string response;
    int64_t time_unix_ns = 0;
    bool persisted = false;
    bool done = false;
  };
  void ExpireLocked(int64_t now_unix_ns);
  void EvictOneLocked();
  std::string TextLocked() const;  // the persisted answers, as the file

  const Options options_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> entries_;
  uint64_t generation_ = 0;  // of the persisted answers, under mu_
  std::mutex file_mu_;       // the file's writer
  uint64_t written_generation_ = 0;
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_REQUEST_IDS_H_
