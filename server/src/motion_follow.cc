// The motion service's calls that follow and cancel one motion:
// CancelMotion, WatchMotion (a TickedWriter) and ListMotions.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_calls.h"
#include "motion_convert.h"
#include "pagination.h"
#include "reactors.h"
#include "ticked_writer.h"
#include "unary.h"

namespace d2delta::server {
namespace {

// One WatchMotion call: the status at once, then when the interval has
// passed or an output event fired, and last the final status.
class MotionWatch final
    : public internal::TickedWriter<v1::WatchMotionResponse> {
 public:
  MotionWatch(const ServiceContext& sc, internal::Ticker* ticker,
              grpc::CallbackServerContext* ctx, int64_t interval_ns,
              MotionEntry entry, internal::OpenedStream opened)
      : TickedWriter(sc, ticker, ctx, "WatchMotion", std::move(opened)),
        interval_ns_(interval_ns),
        entry_(std::move(entry)) {
    StartTicking();
  }

 private:
  bool Next(int64_t now_ns, v1::WatchMotionResponse* message,
            bool* last) override {
    const core::Motion& m = *entry_.motion;
    const bool ended = core::IsFinal(m.outcome());
    const size_t fired = FiredEvents(m);
    if (!ended && fired == fired_ && next_ns_ != 0 && now_ns < next_ns_) {
      return false;
    }
    fired_ = fired;
    next_ns_ = now_ns + interval_ns_;
    *message->mutable_motion() = internal::ToProto(entry_, sc_.motion->clock());
    // The outcome read by ToProto decides: a status that shows the end is
    // the last one.
    const v1::MotionOutcome o = message->motion().outcome();
    *last = o != v1::MOTION_OUTCOME_QUEUED && o != v1::MOTION_OUTCOME_RUNNING;
    return true;
  }

  static size_t FiredEvents(const core::Motion& m) {
    size_t n = 0;
    for (size_t i = 0; i < m.output_events().size(); ++i) {
      if (m.event_fired_ns(i) >= 0) ++n;
    }
    return n;
  }

  const int64_t interval_ns_;
  const MotionEntry entry_;
  int64_t next_ns_ = 0;
  size_t fired_ = 0;
};

using RefusedWatch =
    internal::Refused<grpc::ServerWriteReactor<v1::WatchMotionResponse>>;

}  // namespace

grpc::ServerUnaryReactor* MotionServiceImpl::CancelMotion(
    grpc::CallbackServerContext* ctx, const v1::CancelMotionRequest* request,
    v1::CancelMotionResponse* response) {
  return internal::Unary(
      ctx, sc_, "CancelMotion", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        bool cancelled = false;
        absl::StatusOr<MotionEntry> e =
            rt.Cancel(request->motion_id(),
                      internal::FromProto(request->category()), &cancelled);
        if (!e.ok()) return e.status();
        response->set_cancelled(cancelled);
        // Read after the request, as Stop's: the cycle that takes it is
        // this one or the next.
        if (cancelled) {
          response->set_request_cycle(rt.controller().started_cycle());
        }
        *response->mutable_motion() = internal::ToProto(*e, rt.clock());
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::ListMotions(
    grpc::CallbackServerContext* ctx, const v1::ListMotionsRequest* request,
    v1::ListMotionsResponse* response) {
  return internal::Unary(
      ctx, sc_, "ListMotions", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        std::vector<MotionEntry> motions = rt.Motions();  // newest first
        std::string next;
        if (absl::Status s = internal::TakePage(
                &motions, [](const MotionEntry& e) { return e.motion->id(); },
                /*descending=*/true, request->page_size(),
                request->page_token(), "motions", &next);
            !s.ok()) {
          return s;
        }
        for (const MotionEntry& e : motions) {
          v1::MotionStatus* m = response->add_motions();
          *m = internal::ToProto(e, rt.clock());
          m->clear_output_events();
        }
        response->set_next_page_token(next);
        return absl::OkStatus();
      });
}

grpc::ServerWriteReactor<v1::WatchMotionResponse>*
MotionServiceImpl::WatchMotion(grpc::CallbackServerContext* ctx,
                               const v1::WatchMotionRequest* request) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "WatchMotion");
  if (!opened.ok()) return new RefusedWatch(opened.status());
  absl::StatusOr<int64_t> interval_ns =
      internal::IntervalNs(request->has_interval(), request->interval(),
                           100'000'000, 10'000'000, "interval", "10 ms");
  if (!interval_ns.ok()) return new RefusedWatch(interval_ns.status());
  absl::StatusOr<MotionEntry> e = sc_.motion->Get(request->motion_id());
  if (!e.ok()) return new RefusedWatch(e.status());
  return new MotionWatch(sc_, ticker_, ctx, *interval_ns, *std::move(e),
                         *std::move(opened));
}

}  // namespace d2delta::server
