#include "http/http_endpoint.h"

#include <httplib.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "d2delta/server/status_mapping.h"
#include "d2delta/util/error_info.h"
#include "http/elastic_pool.h"
#include "http/tls_context.h"
#include "listen_address.h"

namespace d2delta::server::http {
namespace {

// Who may load what on the HMI's pages: only this origin, no inline
// scripts or styles, no framing (docs/http.md).
constexpr char kContentSecurityPolicy[] =
    "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; "
    "script-src 'self'; connect-src 'self'; object-src 'none'; "
    "base-uri 'none'; frame-ancestors 'none'";

constexpr char kNoHmiPage[] =
    "<!doctype html><meta charset=utf-8><title>d2deltad</title>"
    "<p>d2deltad serves the HTTP/JSON API here (docs/http.md), but the HMI "
    "is not installed: build with -DD2DELTA_BUILD_WEB=ON, or set "
    "http.web_root.</p>\n";

// Headers a browser's Connect client sends, for CORS preflights.
constexpr char kAllowedHeaders[] =
    "Content-Type, Connect-Protocol-Version, Connect-Timeout-Ms, "
    "Authorization, X-User-Agent, X-Grpc-Web, Connect-Accept-Encoding, "
    "Connect-Content-Encoding";

constexpr char kJsonUtf8[] = "application/json; charset=utf-8";

void ErrorReply(httplib::Response& res, const grpc::Status& status) {
  res.status = HttpStatusOf(status.error_code());
  res.set_content(ErrorJson(status), kJsonUtf8);
}

// A stream that fails before its first message: HTTP 200 and the error in
// the end-of-stream message, as the protocol wants.
void StreamErrorReply(httplib::Response& res, const grpc::Status& status,
                      Codec codec) {
  res.status = 200;
  res.set_content(Envelope(kFlagEndStream, EndStreamJson(status)),
                  codec == Codec::kJson ? "application/connect+json"
                                        : "application/connect+proto");
}

grpc::Status Invalid(absl::string_view message, absl::string_view field) {
  return ToGrpcStatus(util::WithErrorInfo(absl::InvalidArgumentError(message),
                                          util::kReasonInvalidValue,
                                          std::string(field)));
}

grpc::Status Unsupported(absl::string_view message) {
  return ToGrpcStatus(util::WithErrorInfo(absl::UnimplementedError(message),
                                          util::kReasonNotSupported));
}

// 415: the content type does not fit the method (`takes` says what does).
void WrongContentType(const httplib::Request& req, httplib::Response& res,
                      absl::string_view takes) {
  res.status = 415;
  res.set_content(
      absl::StrCat("Content-Type \"", req.get_header_value("Content-Type"),
                   "\": ", req.path, " ", takes, "\n"),
      "text/plain");
}

bool Printable(const std::string& s) {
  for (char c : s) {
    if (c < 0x20 || c > 0x7e) return false;
  }
  return true;
}

// Connect-Timeout-Ms: at most 10 digits (the protocol's rule).
std::optional<int64_t> ParseTimeout(const std::string& text, bool* bad) {
  *bad = false;
  if (text.empty()) return std::nullopt;
  int64_t ms = 0;
  if (text.size() > 10 || !absl::SimpleAtoi(text, &ms) || ms <= 0) {
    *bad = true;
    return std::nullopt;
  }
  return ms;
}

bool IdentityEncoding(const std::string& encoding) {
  return encoding.empty() || absl::EqualsIgnoreCase(encoding, "identity");
}

}  // namespace

HttpEndpoint::HttpEndpoint(const EndpointOptions& options,
                           ConnectBridge* bridge, const Logger* log)
    : options_(options),
      bridge_(bridge),
      log_(log),
      loopback_(runtime::IsLoopbackAddress(options.http.listen_address)) {}

HttpEndpoint::~HttpEndpoint() {
  if (!stopped_) Stop(std::chrono::milliseconds::max());
}

bool HttpEndpoint::Stop(std::chrono::milliseconds max_wait) {
  stopped_ = true;
  BeginShutdown();
  bridge_->CancelAll();
  if (http_ != nullptr) http_->stop();
  if (!thread_.joinable()) return true;
  bool done;
  {
    std::unique_lock<std::mutex> lock(mu_);
    done = cv_.wait_for(lock, max_wait, [&] { return listen_done_; });
  }
  if (!done) {
    thread_.detach();
    return false;
  }
  thread_.join();
  return true;
}

std::string HttpEndpoint::url() const {
  return absl::StrCat(options_.tls ? "https://" : "http://", address_, "/");
}

void HttpEndpoint::BeginShutdown() {
  closing_ = true;
  bridge_->CancelStreams();
}

absl::StatusOr<std::unique_ptr<HttpEndpoint>> HttpEndpoint::Start(
    const EndpointOptions& options, ConnectBridge* bridge, const Logger* log) {
  const std::string& listen = options.http.listen_address;
  absl::StatusOr<internal::HostPort> hp =
      internal::ParseListenAddress(listen, "http.listen_address");
  if (!hp.ok()) return hp.status();
  const std::string& host = hp->host;
  const int port = hp->port;
  // A browser tab closed mid-write must not kill the server: writes to a
  // closed socket fail with EPIPE instead of raising SIGPIPE.
  std::signal(SIGPIPE, SIG_IGN);
  std::unique_ptr<HttpEndpoint> e(new HttpEndpoint(options, bridge, log));
  if (options.tls) {
    std::string why;
    const runtime::TlsSettings tls = *options.tls;
    auto server = std::make_unique<httplib::SSLServer>(
        [&tls, &why](SSL_CTX& ctx) { return ConfigureTls(ctx, tls, &why); });
    if (!server->is_valid()) {
      return absl::InternalError(
          absl::StrCat("http: cannot make the TLS context: ", why));
    }
    e->http_ = std::move(server);
  } else {
    e->http_ = std::make_unique<httplib::Server>();
  }
  e->Route();
  const int bound = port == 0
                        ? e->http_->bind_to_any_port(host)
                        : (e->http_->bind_to_port(host, port) ? port : -1);
  if (bound <= 0) {
    return absl::UnavailableError(
        absl::StrCat("http: cannot listen on ", listen,
                     " (address in use, or not a local address?)"));
  }
  e->address_ = internal::FormatHostPort(host, bound);
  e->thread_ = std::thread([self = e.get()] {
    // Returns once every connection's thread has ended (the pool joins).
    self->http_->listen_after_bind();
    std::lock_guard<std::mutex> lock(self->mu_);
    self->listen_done_ = true;
    self->cv_.notify_all();
  });
  // stop() stops only a running server: wait until it runs, so that a
  // just-started endpoint can be destroyed without hanging.
  for (int i = 0; i < 5000 && !e->http_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return e;
}

bool HttpEndpoint::HostAllowed(const std::string& host_header) const {
  // On loopback, only the loopback names: a page elsewhere whose DNS name
  // is rebound to 127.0.0.1 sends its own name and is refused.
  if (!loopback_ || host_header.empty()) return true;
  std::string host = host_header;
  if (!host.empty() && host.front() == '[') {
    host = host.substr(0, host.find(']') + 1);
  } else {
    host = host.substr(0, host.rfind(':'));
  }
  return host == "localhost" || host == "[::1]" ||
         runtime::IsLoopbackAddress(host + ":0");
}

bool HttpEndpoint::PreRoute(const httplib::Request& req,
                            httplib::Response& res) {
  if (!HostAllowed(req.get_header_value("Host"))) {
    res.status = 421;
    res.set_content(
        absl::StrCat("d2deltad listens on loopback and serves only the Host "
                     "names 127.0.0.1, localhost and [::1], not \"",
                     req.get_header_value("Host"), "\"\n"),
        "text/plain");
    return true;
  }
  const std::string origin = req.get_header_value("Origin");
  const bool cors =
      !origin.empty() &&
      std::find(options_.http.cors_allowed_origins.begin(),
                options_.http.cors_allowed_origins.end(),
                origin) != options_.http.cors_allowed_origins.end();
  if (cors) {
    res.set_header("Access-Control-Allow-Origin", origin);
    res.set_header("Vary", "Origin");
    res.set_header("Access-Control-Expose-Headers",
                   "Connect-Protocol-Version, Connect-Content-Encoding, "
                   "Content-Encoding");
  }
  if (req.method == "OPTIONS") {
    // A preflight: answered here, with the CORS headers only for the
    // listed origins (the browser refuses the call otherwise).
    res.status = cors ? 204 : 403;
    if (cors) {
      res.set_header("Access-Control-Allow-Methods", "GET, POST");
      res.set_header("Access-Control-Allow-Headers", kAllowedHeaders);
      res.set_header("Access-Control-Max-Age", "7200");
    }
    return true;
  }
  // Bodies only with a length, and not compressed: cpp-httplib 0.11.4
  // enforces set_payload_max_length only on a Content-Length, and would
  // inflate a compressed body without any bound (a gzip bomb). This runs
  // after the headers, before the body is read.
  if (req.method == "POST" || req.method == "PUT" || req.method == "PATCH" ||
      req.method == "DELETE") {
    if (req.has_header("Transfer-Encoding")) {
      res.status = 501;
      res.set_header("Connection", "close");
      res.set_content(
          "a request body must come with Content-Length, not "
          "Transfer-Encoding\n",
          "text/plain");
      return true;
    }
    if (!req.has_header("Content-Length")) {
      res.status = 411;
      res.set_header("Connection", "close");
      res.set_content("a request body needs Content-Length\n", "text/plain");
      return true;
    }
    if (!IdentityEncoding(req.get_header_value("Content-Encoding"))) {
      res.status = 415;
      res.set_header("Connection", "close");
      res.set_content(absl::StrCat("Content-Encoding \"",
                                   req.get_header_value("Content-Encoding"),
                                   "\": request bodies are not compressed "
                                   "(identity only)\n"),
                      "text/plain");
      return true;
    }
  }
  if (closing_) {
    ErrorReply(res, ToGrpcStatus(util::WithErrorInfo(
                        absl::UnavailableError("the server is shutting down"),
                        util::kReasonShuttingDown)));
    return true;
  }
  return false;
}

void HttpEndpoint::Route() {
  httplib::Server& h = *http_;
  const size_t max_threads = static_cast<size_t>(options_.http.max_threads);
  h.new_task_queue = [max_threads] { return new ElasticPool(4, max_threads); };
  h.set_payload_max_length(options_.max_body_bytes);
  // Jog updates arrive every ~100 ms on one connection for minutes: keep
  // it open for many requests; an idle one gives its thread back after 1 s
  // (also the longest a kept-alive connection delays shutdown).
  h.set_keep_alive_max_count(100000);
  h.set_keep_alive_timeout(1);
  h.set_read_timeout(5, 0);
  // A stream whose browser stops reading ends after 2 s of blocked writes
  // (its thread is freed, and shutdown is never held longer).
  h.set_write_timeout(2, 0);
  h.set_pre_routing_handler(
      [this](const httplib::Request& req, httplib::Response& res) {
        return PreRoute(req, res) ? httplib::Server::HandlerResponse::Handled
                                  : httplib::Server::HandlerResponse::Unhandled;
      });
  h.set_post_routing_handler(
      [](const httplib::Request&, httplib::Response& res) {
        res.set_header("Content-Security-Policy", kContentSecurityPolicy);
        res.set_header("X-Content-Type-Options", "nosniff");
        res.set_header("X-Frame-Options", "DENY");
        res.set_header("Referrer-Policy", "no-referrer");
        res.set_header("Cache-Control", "no-cache");
      });
  const std::string call = R"(/d2delta\.v1\.[A-Za-z0-9_]+/[A-Za-z0-9_]+)";
  h.Post(call, [this](const httplib::Request& req, httplib::Response& res) {
    Call(req, res, false);
  });
  h.Get(call, [this](const httplib::Request& req, httplib::Response& res) {
    Call(req, res, true);
  });
  const std::string& root = options_.http.web_root;
  std::error_code ignored;
  if (!root.empty() &&
      std::filesystem::is_regular_file(root + "/index.html", ignored)) {
    h.set_mount_point("/", root);
    // Not "application/javascript", which cpp-httplib brotli-compresses on
    // every request at its slowest quality (about 0.3 s for the bundle: most
    // of the first frame's time).
    h.set_file_extension_and_mimetype_mapping(
        "js", "application/javascript; charset=utf-8");
  } else {
    h.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(kNoHmiPage, "text/html; charset=utf-8");
    });
  }
}

std::shared_ptr<void> HttpEndpoint::TakeStreamSlot() {
  if (streams_.fetch_add(1) >= options_.http.max_streams) {
    streams_.fetch_sub(1);
    return nullptr;
  }
  // Given back when the last holder lets go (a stream's releaser).
  return std::shared_ptr<void>(static_cast<void*>(this),
                               [this](void*) { streams_.fetch_sub(1); });
}

grpc::Status HttpEndpoint::TooManyStreams() const {
  return ToGrpcStatus(util::Error(
      absl::ResourceExhaustedError(absl::StrCat(
          "the HTTP listener has http.max_streams = ",
          options_.http.max_streams,
          " streams and waits open; close one (a browser tab needs one)")),
      util::kReasonTooManyStreams,
      {{util::kMetaLimit, absl::StrCat(options_.http.max_streams)}}));
}

void HttpEndpoint::Call(const httplib::Request& req, httplib::Response& res,
                        bool get) {
  absl::StatusOr<MethodInfo> info = bridge_->Resolve(req.path);
  if (!info.ok()) {
    ErrorReply(res, ToGrpcStatus(info.status()));
    return;
  }
  CallRequest base;
  base.path = req.path;
  base.peer = HttpPeer(req.remote_addr, req.remote_port);
  // A header gRPC could not carry is dropped: the call then has no token
  // (UNAUTHENTICATED when authentication is on).
  if (std::string a = req.get_header_value("Authorization"); Printable(a)) {
    base.authorization = std::move(a);
  }
  const std::optional<Codec> stream_codec =
      StreamCodecOf(req.get_header_value("Content-Type"));
  const auto fail = [&](const grpc::Status& status) {
    if (stream_codec && !get) {
      StreamErrorReply(res, status, *stream_codec);
    } else {
      ErrorReply(res, status);
    }
  };
  bool bad_timeout = false;
  base.timeout_ms =
      ParseTimeout(req.get_header_value("Connect-Timeout-Ms"), &bad_timeout);
  if (bad_timeout) {
    fail(Invalid(absl::StrCat("Connect-Timeout-Ms \"",
                              req.get_header_value("Connect-Timeout-Ms"),
                              "\" must be a positive integer of at most 10 "
                              "digits (milliseconds)"),
                 "Connect-Timeout-Ms"));
    return;
  }
  if (info->client_streaming) {
    fail(bridge_->RefuseClientStream(*info, base));
    return;
  }
  if (get) {
    if (!info->get_allowed || info->server_streaming) {
      res.set_header("Allow", "POST");
      res.status = 405;
      const grpc::Status s = Unsupported(
          absl::StrCat(req.path,
                       " changes the robot or the cell (or streams): call it "
                       "with POST; GET is for side-effect-free methods only"));
      res.set_content(ErrorJson(s), kJsonUtf8);
      return;
    }
    const std::string encoding = req.get_param_value("encoding");
    const std::optional<Codec> codec =
        encoding == "json"    ? std::optional<Codec>(Codec::kJson)
        : encoding == "proto" ? std::optional<Codec>(Codec::kProto)
                              : std::nullopt;
    if (!codec) {
      ErrorReply(res,
                 Invalid(absl::StrCat("GET parameter encoding=\"", encoding,
                                      "\" must be json or proto"),
                         "encoding"));
      return;
    }
    if (!IdentityEncoding(req.get_param_value("compression"))) {
      ErrorReply(res, Unsupported(absl::StrCat(
                          "compression \"", req.get_param_value("compression"),
                          "\" is not supported (identity only)")));
      return;
    }
    std::string message = req.get_param_value("message");
    if (req.get_param_value("base64") == "1") {
      std::optional<std::string> decoded = DecodeBase64Any(message);
      if (!decoded) {
        ErrorReply(res, Invalid("GET parameter message is not base64 "
                                "(base64=1)",
                                "message"));
        return;
      }
      message = *std::move(decoded);
    }
    Unary(*info, base, message, *codec, res);
    return;
  }
  if (info->server_streaming) {
    Stream(*info, base, req, res);
    return;
  }
  const std::optional<Codec> codec =
      UnaryCodecOf(req.get_header_value("Content-Type"));
  if (!codec) {
    WrongContentType(req, res, "takes application/json or application/proto");
    return;
  }
  // (A Content-Encoding was refused before the body was read: PreRoute.)
  Unary(*info, base, req.body, *codec, res);
}

void HttpEndpoint::Unary(const MethodInfo& info, const CallRequest& base,
                         const std::string& body, Codec codec,
                         httplib::Response& res) {
  absl::StatusOr<std::string> message =
      DecodeMessage(codec, body, info.method->input_type());
  if (!message.ok()) {
    ErrorReply(res, ToGrpcStatus(util::WithErrorInfo(
                        message.status(), util::kReasonInvalidValue, "body")));
    return;
  }
  CallRequest call = base;
  call.message = *std::move(message);
  // A long poll holds its thread like a stream: it counts as one.
  std::shared_ptr<void> slot;
  if (info.method->full_name() == "d2delta.v1.MotionService.WaitMotion") {
    slot = TakeStreamSlot();
    if (slot == nullptr) {
      ErrorReply(res, TooManyStreams());
      return;
    }
  }
  UnaryResult result = bridge_->Unary(call);
  if (!result.status.ok()) {
    ErrorReply(res, result.status);
    return;
  }
  absl::StatusOr<std::string> out =
      EncodeMessage(codec, result.message, info.method->output_type());
  if (!out.ok()) {
    ErrorReply(res, ToGrpcStatus(out.status()));
    return;
  }
  res.status = 200;
  // With a charset, which Connect allows: cpp-httplib then leaves the body
  // uncompressed (it compresses "application/json" exactly, with brotli at
  // its slowest quality when the browser accepts it: 100+ ms for a large
  // batch answer).
  res.set_content(*out,
                  codec == Codec::kJson ? kJsonUtf8 : "application/proto");
}

void HttpEndpoint::Stream(const MethodInfo& info, const CallRequest& base,
                          const httplib::Request& req, httplib::Response& res) {
  const std::optional<Codec> codec =
      StreamCodecOf(req.get_header_value("Content-Type"));
  if (!codec) {
    WrongContentType(req, res,
                     "is a server stream: it takes application/connect+json "
                     "or application/connect+proto with one enveloped message "
                     "(docs/http.md)");
    return;
  }
  if (!IdentityEncoding(req.get_header_value("Connect-Content-Encoding"))) {
    StreamErrorReply(res,
                     Unsupported(absl::StrCat(
                         "Connect-Content-Encoding \"",
                         req.get_header_value("Connect-Content-Encoding"),
                         "\" is not supported (identity only)")),
                     *codec);
    return;
  }
  absl::StatusOr<EnvelopeView> envelope = ReadSingleEnvelope(req.body);
  if (!envelope.ok()) {
    StreamErrorReply(res,
                     ToGrpcStatus(util::WithErrorInfo(
                         envelope.status(), util::kReasonInvalidValue, "body")),
                     *codec);
    return;
  }
  if ((envelope->flags & kFlagCompressed) != 0) {
    StreamErrorReply(res, Unsupported("a compressed message (identity only)"),
                     *codec);
    return;
  }
  absl::StatusOr<std::string> message =
      DecodeMessage(*codec, envelope->payload, info.method->input_type());
  if (!message.ok()) {
    StreamErrorReply(res,
                     ToGrpcStatus(util::WithErrorInfo(
                         message.status(), util::kReasonInvalidValue, "body")),
                     *codec);
    return;
  }
  // Each HTTP stream holds a thread: bounded, so that unary calls (Stop)
  // always find one.
  std::shared_ptr<void> slot = TakeStreamSlot();
  if (slot == nullptr) {
    StreamErrorReply(res, TooManyStreams(), *codec);
    return;
  }
  CallRequest call = base;
  call.message = *std::move(message);
  std::shared_ptr<ConnectStream> stream = bridge_->OpenStream(call);
  const google::protobuf::Descriptor* type = info.method->output_type();
  const Codec c = *codec;
  // The last message, written again after kResendAfter without one: a
  // watch that has nothing new (a queued calibration job) would otherwise
  // never notice that its browser has gone. Watch messages are whole
  // snapshots, so the copy says nothing new.
  struct Written {
    std::string envelope;
    std::chrono::steady_clock::time_point at;
  };
  auto written = std::make_shared<Written>();
  res.status = 200;
  res.set_chunked_content_provider(
      c == Codec::kJson ? "application/connect+json"
                        : "application/connect+proto",
      [this, stream, type, c, written](size_t, httplib::DataSink& sink) {
        constexpr auto kResendAfter = std::chrono::seconds(15);
        std::string next;
        // Blocks on the stream's condition variable; the timeout only lets
        // httplib check the socket and its own shutdown between waits.
        switch (stream->Next(std::chrono::milliseconds(250), &next)) {
          case ConnectStream::Event::kIdle: {
            const auto now = std::chrono::steady_clock::now();
            if (written->envelope.empty() || now - written->at < kResendAfter) {
              return true;
            }
            written->at = now;
            return sink.write(written->envelope.data(),
                              written->envelope.size());
          }
          case ConnectStream::Event::kMessage: {
            absl::StatusOr<std::string> out = EncodeMessage(c, next, type);
            if (!out.ok()) {
              const std::string end = Envelope(
                  kFlagEndStream, EndStreamJson(ToGrpcStatus(out.status())));
              sink.write(end.data(), end.size());
              sink.done();
              return true;
            }
            written->envelope = Envelope(0, *out);
            written->at = std::chrono::steady_clock::now();
            return sink.write(written->envelope.data(),
                              written->envelope.size());
          }
          case ConnectStream::Event::kEnd: {
            grpc::Status status = stream->status();
            if (closing_ &&
                status.error_code() == grpc::StatusCode::CANCELLED) {
              status = ToGrpcStatus(util::WithErrorInfo(
                  absl::UnavailableError("the server is shutting down"),
                  util::kReasonShuttingDown));
            }
            const std::string end =
                Envelope(kFlagEndStream, EndStreamJson(status));
            sink.write(end.data(), end.size());
            sink.done();
            return true;
          }
        }
        return false;
      },
      [stream, slot](bool) {
        // The response ended or the browser went away: the call ends too
        // (and the slot is given back with the last copy of `slot`).
        stream->Close();
      });
}

}  // namespace d2delta::server::http
