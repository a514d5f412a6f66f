// The motion service's Jog call (client streaming): the first message
// starts a jog through a hand-over, each one re-arms the deadman.

#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "jog_common.h"
#include "motion_calls.h"
#include "motion_convert.h"
#include "reactors.h"
#include "unary.h"

namespace d2delta::server {
namespace {

// One Jog call. The first message starts the jog; each one re-arms the
// deadman (and renews the lease, so a jogging client needs no separate
// heartbeat). The call finishes when the jog has ended: OK after the
// client's half-close, ABORTED when something else ended it. A cancelled
// call (the client went away) brakes the jog to rest like a half-close.
class JogCall final : public grpc::ServerReadReactor<v1::JogRequest> {
 public:
  JogCall(const ServiceContext& sc, internal::Ticker* ticker,
          grpc::CallbackServerContext* ctx, v1::JogResponse* response,
          internal::OpenedStream opened)
      : sc_(sc),
        ticker_(ticker),
        ctx_(ctx),
        response_(response),
        caller_(std::move(opened.caller.name)),
        ticket_(std::move(opened.ticket)) {
    start_ns_ = sc_.motion->clock().NowNs();
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_) return;
    if (!ok) {  // half-close (or a broken call)
      if (jog_ == nullptr) {
        FinishLocked(InvalidField("mode", "the jog call sent no message"));
        return;
      }
      client_ended_ = true;
      jog_->End();
      WatchLocked();
      return;
    }
    absl::Status s;
    if (jog_ == nullptr) {
      first_request_ = request_;  // for the audit trail
      s = StartLocked();
      if (s.ok()) return;  // OnJogStarted reads on once the loop has it
    } else {
      s = CommandLocked();
    }
    if (!s.ok()) {
      if (jog_ != nullptr) jog_->End();
      if (jog_ == nullptr || jog_->finished()) {
        FinishLocked(s);
      } else {
        pending_error_ = s;  // finish once the jog is at rest
        WatchLocked();
      }
      return;
    }
    StartRead(&request_);
  }

  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    // A start still waiting answers CANCELLED (OnJogStarted finishes then):
    // the call must outlive the hand-over.
    handover_->Cancel();
    if (starting_) return;
    if (jog_ != nullptr) jog_->End();
    FinishLocked(util::WithErrorInfo(
        absl::CancelledError("the client cancelled the jog call"),
        util::kReasonCallerCancelled));
  }

  void OnDone() override {
    ticker_->Remove(this);
    delete this;
  }

 private:
  absl::Status StartLocked() {
    absl::StatusOr<internal::CheckedJogStart> start = internal::CheckJogStart(
        sc_, request_.lease_id(), request_.mode(), request_.frame(),
        request_.axis1_fraction(), request_.axis2_fraction());
    if (!start.ok()) return start.status();
    mode_ = start->request.mode;
    frame_ = start->frame;
    lease_id_ = request_.lease_id();
    starting_ = true;
    sc_.motion->StartJog(
        std::move(start->request), handover_,
        [this](absl::StatusOr<std::shared_ptr<core::JogSession>> jog) {
          OnJogStarted(std::move(jog));
        });
    return absl::OkStatus();
  }

  // The hand-over's answer (on the runtime's thread).
  void OnJogStarted(absl::StatusOr<std::shared_ptr<core::JogSession>> jog) {
    std::lock_guard<std::mutex> lock(mu_);
    starting_ = false;
    if (!jog.ok()) {
      FinishSoonLocked(
          jog.status().code() == absl::StatusCode::kCancelled
              ? util::WithErrorInfo(
                    absl::CancelledError("the client cancelled the jog call"),
                    util::kReasonCallerCancelled)
              : jog.status());
      return;
    }
    jog_ = *std::move(jog);
    commands_ = 1;
    if (handover_->cancelled()) {  // cancelled as it started
      jog_->End();
      FinishSoonLocked(util::WithErrorInfo(
          absl::CancelledError("the client cancelled the jog call"),
          util::kReasonCallerCancelled));
      return;
    }
    // Ends the call when the loop ends the jog (deadman, stop, fault).
    WatchLocked();
    StartRead(&request_);
  }

  absl::Status CommandLocked() {
    double f[2] = {0.0, 0.0};
    if (absl::Status s =
            internal::JogFractions(mode_, frame_, request_.axis1_fraction(),
                                   request_.axis2_fraction(), f);
        !s.ok()) {
      return s;
    }
    MotionRuntime& rt = *sc_.motion;
    (void)rt.leases().Renew(lease_id_);  // a lapsed lease ends the jog
    jog_->Command(f[0], f[1], rt.clock().NowNs());
    ++commands_;
    return absl::OkStatus();
  }

  void WatchLocked() {
    if (watching_) return;
    watching_ = true;
    ticker_->Add(this, [this](int64_t) {
      std::lock_guard<std::mutex> lock(mu_);
      if (finished_) return false;
      if (!jog_->finished()) return true;
      FinishLocked(EndStatus());
      return false;
    });
  }

  absl::Status EndStatus() {
    if (!pending_error_.ok()) return pending_error_;
    internal::FillJogSummary(sc_, *jog_, frame_, commands_, start_ns_,
                             response_);
    return internal::JogEndStatus(sc_, *jog_, client_ended_);
  }

  // Called from a reaction or a ticker task: OnDone cannot run before a
  // reaction has returned, and OnDone's ticker_->Remove waits for a running
  // task. Anything else (the hand-over's answer) uses FinishSoonLocked.
  void FinishLocked(const absl::Status& s) {
    if (finished_) return;
    finished_ = true;
    record_.set_code(s.code());
    // One line per jog: how it started and how it ended. Before Finish,
    // after which the call (and this) may be gone.
    internal::AuditCall(ctx_, sc_, "Jog", caller_, s, &first_request_,
                        response_);
    Finish(ToGrpcStatus(s));
  }

  // Finishes from the ticker's next tick: for the runtime's thread, which
  // is neither a reaction nor a ticker task, so that OnDone (and the delete)
  // cannot run while that thread still holds this call's lock.
  void FinishSoonLocked(const absl::Status& s) {
    finish_status_ = s;
    ticker_->Add(this, [this](int64_t) {
      std::lock_guard<std::mutex> lock(mu_);
      FinishLocked(finish_status_);
      return false;
    });
  }

  const ServiceContext sc_;
  internal::Ticker* const ticker_;
  grpc::CallbackServerContext* const ctx_;
  v1::JogResponse* const response_;
  const std::string caller_;
  StreamBudget::Ticket ticket_;
  internal::CallRecord record_{ctx_, sc_, "Jog"};
  v1::JogRequest first_request_;
  std::mutex mu_;
  v1::JogRequest request_;
  std::shared_ptr<core::JogSession> jog_;
  core::JogMode mode_ = core::JogMode::kJoint;
  core::WorkFrame frame_;
  std::string lease_id_;
  absl::Status pending_error_;
  absl::Status finish_status_;  // for FinishSoonLocked
  const std::shared_ptr<HandOver> handover_ = std::make_shared<HandOver>();
  int64_t start_ns_ = 0;
  int64_t commands_ = 0;
  bool starting_ = false;  // a hand-over is pending: do not finish
  bool client_ended_ = false, watching_ = false, finished_ = false;
};

}  // namespace

grpc::ServerReadReactor<v1::JogRequest>* MotionServiceImpl::Jog(
    grpc::CallbackServerContext* ctx, v1::JogResponse* response) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "Jog");
  if (!opened.ok()) {
    return new internal::Refused<grpc::ServerReadReactor<v1::JogRequest>>(
        opened.status());
  }
  return new JogCall(sc_, ticker_, ctx, response, *std::move(opened));
}

}  // namespace d2delta::server
