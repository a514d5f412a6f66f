#ifndef D2DELTA_SERVER_SRC_TICKED_WRITER_H_
#define D2DELTA_SERVER_SRC_TICKED_WRITER_H_

// Internal: a server-streaming call the ticker writes to (StreamState,
// WatchMotion). The ticker asks the call for its next message (Next) on
// every tick while no write is in flight; a client that stops reading is
// dropped after limits.stalled_stream_timeout, so it never holds a place in
// the stream budget forever and the server never queues for it.

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/service_context.h"
#include "reactors.h"

namespace d2delta::server::internal {

template <typename Response>
class TickedWriter : public grpc::ServerWriteReactor<Response> {
 public:
  TickedWriter(const ServiceContext& sc, Ticker* ticker,
               grpc::CallbackServerContext* ctx, const char* method,
               OpenedStream opened)
      : sc_(sc),
        ticker_(ticker),
        ctx_(ctx),
        method_(method),
        caller_(std::move(opened.caller.name)),
        ticket_(std::move(opened.ticket)),
        record_(ctx, sc_, method) {}

  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_ = false;
    if (!ok || wrote_last_) finishing_ = true;
    if (finishing_ && !finished_) {
      finished_ = true;
      if (!ok) record_.set_code(absl::StatusCode::kCancelled);
      this->Finish(grpc::Status::OK);
    }
  }
  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    finishing_ = true;
    record_.set_code(absl::StatusCode::kCancelled);
    if (!in_flight_ && !finished_) {
      finished_ = true;
      this->Finish(grpc::Status::CANCELLED);
    }
  }
  void OnDone() override {
    ticker_->Remove(this);
    delete this;
  }

 protected:
  /// The derived call's constructor calls this last: from here on the
  /// ticker calls Next.
  void StartTicking() {
    ticker_->Add(this, [this](int64_t now_ns) { return Tick(now_ns); });
  }
  /// Fills `message` if one is due at `now_ns` and returns true; sets
  /// `*last` when it is the final one (the call then finishes OK after it).
  /// Called under the call's lock, on the ticker's thread.
  virtual bool Next(int64_t now_ns, Response* message, bool* last) = 0;

  const ServiceContext sc_;

 private:
  bool Tick(int64_t now_ns) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finishing_ || finished_) return false;
    if (in_flight_ &&
        now_ns - write_started_ns_ > sc_.settings->stalled_stream_timeout_ns) {
      sc_.log->Warning(
          "stream",
          absl::StrCat(
              "dropped ", method_, " caller=", caller_,
              " peer=", internal::PeerOf(ctx_), ": not read for ",
              static_cast<double>(sc_.settings->stalled_stream_timeout_ns) /
                  1e9,
              " s (limits.stalled_stream_timeout)"));
      finishing_ = true;
      ctx_->TryCancel();  // the write then completes, failed: OnWriteDone
      return false;
    }
    if (in_flight_) return true;
    bool last = false;
    if (!Next(now_ns, &message_, &last)) return true;
    in_flight_ = true;
    wrote_last_ = last;
    write_started_ns_ = now_ns;
    this->StartWrite(&message_);
    // After the last message only the stall check is left to do, and
    // OnWriteDone finishes the call.
    return true;
  }

  internal::Ticker* const ticker_;
  grpc::CallbackServerContext* const ctx_;
  const char* const method_;
  const std::string caller_;
  StreamBudget::Ticket ticket_;
  CallRecord record_;
  std::mutex mu_;
  int64_t write_started_ns_ = 0;
  bool in_flight_ = false, wrote_last_ = false;
  bool finishing_ = false, finished_ = false;
  Response message_;
};

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_TICKED_WRITER_H_
