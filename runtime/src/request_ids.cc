#include "d2delta/runtime/request_ids.h"

#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "atomic_file.h"
#include "d2delta/util/file_text.h"

namespace d2delta::runtime {
namespace {

// One line per persisted answer: key, fingerprint, time, response; each
// web-safe base64 (the key holds the caller's name) but the time.
constexpr char kHeader[] = "d2delta-request-ids-1";

}  // namespace

RequestIds::RequestIds(Options options) : options_(std::move(options)) {}

std::string RequestIds::Key(const std::string& caller,
                            const std::string& method,
                            const std::string& request_id) {
  return absl::StrCat(caller, "\n", method, "\n", request_id);
}

absl::Status RequestIds::Load(int64_t now_unix_ns) {
  if (options_.path.empty()) return absl::OkStatus();
  absl::StatusOr<std::optional<std::string>> text =
      util::ReadFileIfExists(options_.path);
  if (!text.ok()) return absl::DataLossError(text.status().message());
  if (!text->has_value()) return absl::OkStatus();
  std::lock_guard<std::mutex> lock(mu_);
  bool first = true;
  for (absl::string_view line : absl::StrSplit(**text, '\n')) {
    if (line.empty()) continue;
    if (first) {
      first = false;
      if (line != kHeader) {
        return absl::DataLossError(absl::StrCat(
            options_.path, ": not a request id file (first line \"", line,
            "\"): move it away"));
      }
      continue;
    }
    std::vector<absl::string_view> f = absl::StrSplit(line, '\t');
    Entry e;
    std::string key;
    if (f.size() != 4 || !absl::WebSafeBase64Unescape(f[0], &key) ||
        !absl::WebSafeBase64Unescape(f[1], &e.fingerprint) ||
        !absl::SimpleAtoi(f[2], &e.time_unix_ns) ||
        !absl::WebSafeBase64Unescape(f[3], &e.response)) {
      return absl::DataLossError(
          absl::StrCat(options_.path, ": a line cannot be read: move it away"));
    }
    e.persisted = e.done = true;
    entries_[key] = std::move(e);
  }
  ExpireLocked(now_unix_ns);
  return absl::OkStatus();
}

RequestIds::Found RequestIds::Begin(const std::string& key,
                                    const std::string& fingerprint,
                                    bool persisted, int64_t now_unix_ns,
                                    std::string* response) {
  std::lock_guard<std::mutex> lock(mu_);
  ExpireLocked(now_unix_ns);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    if (entries_.size() >= options_.capacity) EvictOneLocked();
    Entry e;
    e.fingerprint = fingerprint;
    e.time_unix_ns = now_unix_ns;
    e.persisted = persisted;
    entries_[key] = std::move(e);
    return Found::kNew;
  }
  if (it->second.fingerprint != fingerprint) return Found::kMismatch;
  if (!it->second.done) return Found::kPending;
  *response = it->second.response;
  return Found::kDone;
}

void RequestIds::EvictOneLocked() {
  // A full table must not refuse calls: the oldest finished move or job
  // answer goes first, then the oldest persisted one; a call still running
  // is never dropped (its retry would run it twice).
  for (const bool persisted : {false, true}) {
    auto oldest = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (!it->second.done || it->second.persisted != persisted) continue;
      if (oldest == entries_.end() ||
          it->second.time_unix_ns < oldest->second.time_unix_ns) {
        oldest = it;
      }
    }
    if (oldest != entries_.end()) {
      entries_.erase(oldest);
      return;
    }
  }
}

absl::Status RequestIds::Finish(const std::string& key, std::string response) {
  std::string text;
  uint64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(key);
    if (it == entries_.end()) return absl::OkStatus();  // expired meanwhile
    it->second.response = std::move(response);
    it->second.done = true;
    if (!it->second.persisted || options_.path.empty()) {
      return absl::OkStatus();
    }
    text = TextLocked();
    generation = ++generation_;
  }
  // The disk outside the table's lock: no call waits for a write. A newer
  // snapshot is never overwritten by an older one.
  std::lock_guard<std::mutex> lock(file_mu_);
  if (generation <= written_generation_) return absl::OkStatus();
  written_generation_ = generation;
  return internal::WriteFileAtomically(options_.path, text);
}

void RequestIds::Forget(const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.erase(key);
}

size_t RequestIds::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return entries_.size();
}

void RequestIds::ExpireLocked(int64_t now_unix_ns) {
  for (auto it = entries_.begin(); it != entries_.end();) {
    const int64_t window = it->second.persisted ? options_.persisted_window_ns
                                                : options_.window_ns;
    // Pending calls are never dropped: their Finish must find them.
    if (it->second.done && now_unix_ns - it->second.time_unix_ns > window) {
      it = entries_.erase(it);
    } else {
      ++it;
    }
  }
}

std::string RequestIds::TextLocked() const {
  std::string text = absl::StrCat(kHeader, "\n");
  for (const auto& [key, e] : entries_) {
    if (!e.persisted || !e.done) continue;
    absl::StrAppend(&text, absl::WebSafeBase64Escape(key), "\t",
                    absl::WebSafeBase64Escape(e.fingerprint), "\t",
                    e.time_unix_ns, "\t", absl::WebSafeBase64Escape(e.response),
                    "\n");
  }
  return text;
}

}  // namespace d2delta::runtime
