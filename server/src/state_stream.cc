// The motion service's StreamState call: a reactor the ticker writes to.

#include <memory>
#include <mutex>
#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_calls.h"
#include "motion_convert.h"
#include "reactors.h"
#include "unary.h"

namespace d2delta::server {
namespace {

using internal::DurationToNs;
using internal::StateNow;

// One StreamState call: the ticker writes a state message whenever the
// interval has passed and no write is in flight.
class StateStream final
    : public grpc::ServerWriteReactor<v1::StreamStateResponse> {
 public:
  // `frame`: the placement of `frame_id` when the call started, kept for
  // the whole stream (a later change or deletion of the frame does not
  // silently change what the coordinates mean).
  StateStream(const ServiceContext& sc, internal::Ticker* ticker,
              grpc::CallbackServerContext* ctx, int64_t interval_ns,
              std::string frame_id, const core::WorkFrame& frame,
              internal::OpenedStream opened)
      : sc_(sc),
        ticker_(ticker),
        ctx_(ctx),
        interval_ns_(interval_ns),
        frame_id_(std::move(frame_id)),
        frame_(frame),
        caller_(std::move(opened.caller.name)),
        ticket_(std::move(opened.ticket)) {
    ticker_->Add(this, [this](int64_t now_ns) { return Tick(now_ns); });
  }
  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_ = false;
    if (!ok) finishing_ = true;
    if (finishing_ && !finished_) {
      finished_ = true;
      if (!ok) record_.set_code(absl::StatusCode::kCancelled);
      Finish(grpc::Status::OK);
    }
  }
  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    finishing_ = true;
    record_.set_code(absl::StatusCode::kCancelled);
    if (!in_flight_ && !finished_) {
      finished_ = true;
      Finish(grpc::Status::CANCELLED);
    }
  }
  void OnDone() override {
    ticker_->Remove(this);
    delete this;
  }

 private:
  bool Tick(int64_t now_ns) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finishing_ || finished_) return false;
    // A client that stopped reading: its write has waited for flow-control
    // room too long. Drop it rather than keep its stream (and a place in
    // the stream budget) forever; the server never queues for it.
    if (in_flight_ &&
        now_ns - write_started_ns_ > sc_.settings->stalled_stream_timeout_ns) {
      sc_.log->Warning(
          "stream", absl::StrCat("dropped StreamState caller=", caller_,
                                 " peer=", ctx_->peer(), ": not read for ",
                                 static_cast<double>(
                                     sc_.settings->stalled_stream_timeout_ns) /
                                     1e9,
                                 " s (limits.stalled_stream_timeout)"));
      finishing_ = true;
      ctx_->TryCancel();  // the write then completes, failed: OnWriteDone
      return false;
    }
    if (in_flight_ || (next_ns_ != 0 && now_ns < next_ns_)) return true;
    // Keep the requested rate without drift; after a stall, resume from now
    // rather than sending the missed messages back to back.
    next_ns_ = (next_ns_ == 0 ? now_ns : next_ns_) + interval_ns_;
    if (next_ns_ < now_ns) next_ns_ = now_ns + interval_ns_;
    *message_.mutable_state() = StateNow(sc_, frame_id_, frame_);
    in_flight_ = true;
    write_started_ns_ = now_ns;
    StartWrite(&message_);
    return true;
  }

  const ServiceContext sc_;
  internal::Ticker* const ticker_;
  grpc::CallbackServerContext* const ctx_;
  const int64_t interval_ns_;
  const std::string frame_id_;
  const core::WorkFrame frame_;
  const std::string caller_;
  StreamBudget::Ticket ticket_;
  internal::CallRecord record_{sc_, "StreamState"};
  int64_t write_started_ns_ = 0;
  std::mutex mu_;
  int64_t next_ns_ = 0;
  bool in_flight_ = false, finishing_ = false, finished_ = false;
  v1::StreamStateResponse message_;
};

// A StreamState call refused before it starts (denied, bad request).
using RefusedStream =
    internal::Refused<grpc::ServerWriteReactor<v1::StreamStateResponse>>;

}  // namespace

grpc::ServerWriteReactor<v1::StreamStateResponse>*
MotionServiceImpl::StreamState(grpc::CallbackServerContext* ctx,
                               const v1::StreamStateRequest* request) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "StreamState");
  if (!opened.ok()) return new RefusedStream(opened.status());
  int64_t interval_ns = 10'000'000;
  if (request->has_interval()) interval_ns = DurationToNs(request->interval());
  if (interval_ns < 1'000'000 || interval_ns > 60'000'000'000) {
    return new RefusedStream(InvalidField(
        "interval",
        absl::StrCat("interval = ", static_cast<double>(interval_ns) * 1e-9,
                     " s is outside [1 ms (1 kHz), 60 s]")));
  }
  absl::StatusOr<core::WorkFrame> frame =
      sc_.cell->Snapshot()->Frame("frame", request->frame());
  if (!frame.ok()) return new RefusedStream(frame.status());
  return new StateStream(sc_, ticker_, ctx, interval_ns, request->frame(),
                         *frame, *std::move(opened));
}

}  // namespace d2delta::server
