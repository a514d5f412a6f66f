#include "http/connect_bridge.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "d2delta/server/status_mapping.h"
#include "d2delta/util/error_info.h"
#include "peer.h"

namespace d2delta::server::http {
namespace {

namespace pb = google::protobuf;

grpc::ByteBuffer ToBuffer(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

std::string FromBuffer(const grpc::ByteBuffer& buffer) {
  std::vector<grpc::Slice> slices;
  std::string out;
  if (!buffer.Dump(&slices).ok()) return out;
  for (const grpc::Slice& s : slices) {
    out.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  return out;
}

grpc::Status ShuttingDown() {
  return ToGrpcStatus(
      util::WithErrorInfo(absl::UnavailableError("the server is shutting down"),
                          util::kReasonShuttingDown));
}

// What a client-streaming method is called with over HTTP instead.
const char* UnaryAlternative(const std::string& method) {
  if (method == "Jog") {
    return "StartJog, then UpdateJog more often than the deadman timeout, "
           "then EndJog (the jog session)";
  }
  if (method == "StreamInverseKinematics") {
    return "BatchInverseKinematics (or InverseKinematics per point)";
  }
  return "the method's unary counterpart";
}

}  // namespace

std::string HttpPeer(const std::string& remote_addr, int remote_port) {
  if (remote_addr.find(':') != std::string::npos) {
    return absl::StrCat("http:ipv6:[", remote_addr, "]:", remote_port);
  }
  return absl::StrCat("http:ipv4:", remote_addr, ":", remote_port);
}

ConnectBridge::ConnectBridge(std::shared_ptr<grpc::Channel> channel,
                             const Authorizer* access, RpcMetrics* metrics)
    : channel_(std::move(channel)),
      stub_(channel_),
      access_(access),
      metrics_(metrics) {}

ConnectBridge::~ConnectBridge() { CancelAll(); }

absl::StatusOr<MethodInfo> ConnectBridge::Resolve(
    absl::string_view path) const {
  absl::string_view rest = path;
  const bool slash = absl::ConsumePrefix(&rest, "/");
  const size_t cut = rest.find('/');
  const absl::string_view service = rest.substr(0, cut);
  const pb::ServiceDescriptor* s =
      slash && cut != absl::string_view::npos &&
              absl::StartsWith(service, "d2delta.v1.")
          ? pb::DescriptorPool::generated_pool()->FindServiceByName(
                std::string(service))
          : nullptr;
  const pb::MethodDescriptor* m =
      s != nullptr ? s->FindMethodByName(std::string(rest.substr(cut + 1)))
                   : nullptr;
  if (m == nullptr) {
    return util::Error(
        absl::NotFoundError(absl::StrCat(
            "no method at \"", path,
            "\": the API's methods are at /d2delta.v1.SERVICE/METHOD "
            "(docs/api.md)")),
        util::kReasonUnknownName, {{util::kMetaValue, std::string(path)}});
  }
  MethodInfo info;
  info.method = m;
  info.server_streaming = m->server_streaming();
  info.client_streaming = m->client_streaming();
  info.get_allowed =
      m->options().idempotency_level() == pb::MethodOptions::NO_SIDE_EFFECTS;
  return info;
}

void ConnectBridge::Prepare(grpc::ClientContext* ctx,
                            const CallRequest& request) const {
  if (!request.authorization.empty()) {
    ctx->AddMetadata("authorization", request.authorization);
  }
  ctx->AddMetadata(internal::kHttpPeerMetadata, request.peer);
  if (request.timeout_ms) {
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(*request.timeout_ms));
  }
}

bool ConnectBridge::Track(grpc::ClientContext* ctx, bool stream) {
  std::lock_guard<std::mutex> lock(mu_);
  if (closing_) return false;
  (stream ? streams_ : unary_).insert(ctx);
  return true;
}

void ConnectBridge::Untrack(grpc::ClientContext* ctx) {
  std::lock_guard<std::mutex> lock(mu_);
  unary_.erase(ctx);
  streams_.erase(ctx);
}

void ConnectBridge::CancelStreams() {
  std::lock_guard<std::mutex> lock(mu_);
  closing_ = true;
  for (grpc::ClientContext* ctx : streams_) ctx->TryCancel();
}

void ConnectBridge::CancelAll() {
  std::lock_guard<std::mutex> lock(mu_);
  closing_ = true;
  for (grpc::ClientContext* ctx : streams_) ctx->TryCancel();
  for (grpc::ClientContext* ctx : unary_) ctx->TryCancel();
}

UnaryResult ConnectBridge::Unary(const CallRequest& request) {
  grpc::ClientContext ctx;
  Prepare(&ctx, request);
  if (!Track(&ctx, false)) return {ShuttingDown(), ""};
  const grpc::ByteBuffer in = ToBuffer(request.message);
  grpc::ByteBuffer out;
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  grpc::Status status;
  stub_.UnaryCall(&ctx, request.path, grpc::StubOptions(), &in, &out,
                  [&](grpc::Status s) {
                    // Notified under the lock: the waiter's stack frame
                    // (mu, cv) lives until it has seen `done`.
                    std::lock_guard<std::mutex> lock(mu);
                    status = std::move(s);
                    done = true;
                    cv.notify_one();
                  });
  {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [&] { return done; });
  }
  Untrack(&ctx);
  UnaryResult result;
  result.status = std::move(status);
  if (result.status.ok()) result.message = FromBuffer(out);
  return result;
}

grpc::Status ConnectBridge::RefuseClientStream(const MethodInfo& info,
                                               const CallRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  const std::string service = info.method->service()->full_name();
  const std::string& method = info.method->name();
  std::vector<absl::string_view> authorization;
  if (!request.authorization.empty()) {
    authorization.push_back(request.authorization);
  }
  absl::Status s =
      access_->Authorize(service, method, authorization, request.peer).status();
  if (s.ok()) {
    s = util::Error(absl::UnimplementedError(absl::StrCat(
                        service, "/", method,
                        " streams from the client, which HTTP/1.1 "
                        "(the Connect protocol here) cannot carry: use ",
                        UnaryAlternative(method), ", or gRPC")),
                    util::kReasonNotSupported,
                    {{"alternative", UnaryAlternative(method)}});
  }
  if (metrics_ != nullptr) {
    metrics_->Record(
        absl::StrCat(service, "/", method), "connect", s.code(),
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count());
  }
  return ToGrpcStatus(s);
}

std::shared_ptr<ConnectStream> ConnectBridge::OpenStream(
    const CallRequest& request) {
  std::shared_ptr<ConnectStream> stream(new ConnectStream(this, request));
  stream->Start(request.path);
  return stream;
}

ConnectStream::ConnectStream(ConnectBridge* bridge, const CallRequest& request)
    : bridge_(bridge), request_(ToBuffer(request.message)) {
  bridge_->Prepare(&ctx_, request);
}

void ConnectStream::Start(const std::string& path) {
  if (!bridge_->Track(&ctx_, true)) {
    std::lock_guard<std::mutex> lock(mu_);
    status_ = ShuttingDown();
    done_ = true;
    return;
  }
  tracked_ = true;
  bridge_->stub_.PrepareBidiStreamingCall(&ctx_, path, grpc::StubOptions(),
                                          this);
  StartWriteLast(&request_, grpc::WriteOptions());
  StartRead(&reading_);
  StartCall();
}

void ConnectStream::OnReadDone(bool ok) {
  if (!ok) return;  // the stream ended: OnDone follows
  std::string message = FromBuffer(reading_);
  bool more = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(std::move(message));
    if (closed_) {
      // Close is ending the call: no read, no hold (Close has looked at
      // paused_ already and would never release a new one).
    } else if (queue_.size() < kQueued) {
      more = true;
    } else {
      // Next resumes reading; the hold keeps the call from ending while no
      // read is outstanding.
      paused_ = true;
      AddHold();
    }
    cv_.notify_all();
  }
  if (more) StartRead(&reading_);
}

void ConnectStream::OnDone(const grpc::Status& status) {
  if (tracked_) bridge_->Untrack(&ctx_);
  std::lock_guard<std::mutex> lock(mu_);
  status_ = status;
  done_ = true;
  cv_.notify_all();
}

ConnectStream::Event ConnectStream::Next(std::chrono::milliseconds wait,
                                         std::string* message) {
  bool resume = false;
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait_for(lock, wait, [&] { return !queue_.empty() || done_; });
    if (queue_.empty()) return done_ ? Event::kEnd : Event::kIdle;
    *message = std::move(queue_.front());
    queue_.pop_front();
    if (paused_ && !closed_) {
      paused_ = false;
      resume = true;
    }
  }
  if (resume) {
    StartRead(&reading_);
    RemoveHold();
  }
  return Event::kMessage;
}

grpc::Status ConnectStream::status() {
  std::lock_guard<std::mutex> lock(mu_);
  return status_;
}

void ConnectStream::Close() {
  bool release = false;
  {
    // closed_ and paused_ in one critical section: a read finishing now
    // either saw closed_ (and starts nothing) or paused already (and its
    // hold is released here).
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
    release = paused_;
    paused_ = false;
  }
  ctx_.TryCancel();
  if (release) RemoveHold();
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return done_; });
}

ConnectStream::~ConnectStream() {
  bool done;
  {
    std::lock_guard<std::mutex> lock(mu_);
    done = done_;
  }
  if (!done) Close();
}

}  // namespace d2delta::server::http
