// The motion service's StreamState call (a TickedWriter) and GetRobotState.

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
#include "ticked_writer.h"
#include "unary.h"

namespace d2delta::server {
namespace {

using internal::DurationToNs;
using internal::StateNow;

// One StreamState call: a state message whenever the interval has passed.
class StateStream final
    : public internal::TickedWriter<v1::StreamStateResponse> {
 public:
  // `frame`: the placement of `frame_id` when the call started, kept for
  // the whole stream (a later change or deletion of the frame does not
  // silently change what the coordinates mean).
  StateStream(const ServiceContext& sc, internal::Ticker* ticker,
              grpc::CallbackServerContext* ctx, int64_t interval_ns,
              std::string frame_id, const core::WorkFrame& frame,
              internal::OpenedStream opened)
      : TickedWriter(sc, ticker, ctx, "StreamState", std::move(opened)),
        interval_ns_(interval_ns),
        frame_id_(std::move(frame_id)),
        frame_(frame) {
    StartTicking();
  }

 private:
  bool Next(int64_t now_ns, v1::StreamStateResponse* message,
            bool* /*last*/) override {
    if (next_ns_ != 0 && now_ns < next_ns_) return false;
    // Keep the requested rate without drift; after a stall, resume from now
    // rather than sending the missed messages back to back.
    next_ns_ = (next_ns_ == 0 ? now_ns : next_ns_) + interval_ns_;
    if (next_ns_ < now_ns) next_ns_ = now_ns + interval_ns_;
    *message->mutable_state() = StateNow(sc_, frame_id_, frame_);
    return true;
  }

  const int64_t interval_ns_;
  const std::string frame_id_;
  const core::WorkFrame frame_;
  int64_t next_ns_ = 0;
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
  absl::StatusOr<int64_t> interval_ns =
      internal::IntervalNs(request->has_interval(), request->interval(),
                           10'000'000, 1'000'000, "interval", "1 ms (1 kHz)");
  if (!interval_ns.ok()) return new RefusedStream(interval_ns.status());
  absl::StatusOr<core::WorkFrame> frame =
      sc_.cell->Snapshot()->Frame("frame", request->frame());
  if (!frame.ok()) return new RefusedStream(frame.status());
  return new StateStream(sc_, ticker_, ctx, *interval_ns, request->frame(),
                         *frame, *std::move(opened));
}

grpc::ServerUnaryReactor* MotionServiceImpl::GetRobotState(
    grpc::CallbackServerContext* ctx, const v1::GetRobotStateRequest* request,
    v1::GetRobotStateResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetRobotState", *request, response, [&]() -> absl::Status {
        absl::StatusOr<core::WorkFrame> frame =
            sc_.cell->Snapshot()->Frame("frame", request->frame());
        if (!frame.ok()) return frame.status();
        *response->mutable_state() = StateNow(sc_, request->frame(), *frame);
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
