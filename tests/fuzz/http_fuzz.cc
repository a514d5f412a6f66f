#include "http_fuzz.h"

#include <google/protobuf/util/json_util.h>
#include <httplib.h>

#include <chrono>
#include <cstdint>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace d2delta::fuzz {
namespace {

std::string Envelope(const std::string& payload) {
  std::string out(5, '\0');
  const uint32_t n = static_cast<uint32_t>(payload.size());
  out[1] = static_cast<char>(n >> 24);
  out[2] = static_cast<char>(n >> 16);
  out[3] = static_cast<char>(n >> 8);
  out[4] = static_cast<char>(n);
  return out + payload;
}

// Answers the run must never see. A Connect error body names its code.
bool Bad(int status, const std::string& body) {
  return status >= 500 && status != 501 && status != 503 && status != 504
             ? true
             : absl::StrContains(body, "\"code\":\"internal\"") ||
                   absl::StrContains(body, "\"code\":\"unknown\"");
}

std::string CodeOf(int status, const std::string& body) {
  const size_t at = body.find("\"code\":\"");
  if (at == std::string::npos) return absl::StrCat("HTTP ", status);
  const size_t from = at + 8;
  return body.substr(from, body.find('"', from) - from);
}

}  // namespace

struct HttpFuzzClient::Impl {
  explicit Impl(const std::string& host_port)
      : client(host_port.substr(0, host_port.rfind(':')),
               std::stoi(host_port.substr(host_port.rfind(':') + 1))) {
    client.set_read_timeout(5, 0);
    client.set_write_timeout(5, 0);
    client.set_keep_alive(true);
  }
  httplib::Client client;
};

HttpFuzzClient::HttpFuzzClient(const std::string& host_port)
    : impl_(std::make_unique<Impl>(host_port)) {}

HttpFuzzClient::~HttpFuzzClient() = default;

std::string HttpFuzzClient::Call(const std::string& path, bool server_streaming,
                                 bool client_streaming,
                                 const google::protobuf::Message& request,
                                 Generator* gen, std::string* code_out) {
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(request, &json);
  const int form = gen->Uniform(0, 9);
  std::string body = form <= 5 ? json : request.SerializeAsString();
  bool binary = form == 6 || form == 7;
  if (form == 8 && !body.empty()) {
    // JSON with a few bytes flipped, or cut short.
    body = json;
    if (gen->Chance(0.5)) {
      body.resize(static_cast<size_t>(
          gen->Uniform(0, static_cast<int>(body.size()) - 1)));
    } else {
      for (int k = 0; k < 3; ++k) {
        body[static_cast<size_t>(
            gen->Uniform(0, static_cast<int>(body.size()) - 1))] =
            static_cast<char>(gen->Uniform(0, 255));
      }
    }
  }
  const bool stream = server_streaming || client_streaming;
  std::string type =
      stream
          ? (binary ? "application/connect+proto" : "application/connect+json")
          : (binary ? "application/proto" : "application/json");
  if (form == 9) {
    static const char* kTypes[] = {"text/plain", "application/json",
                                   "application/connect+json",
                                   "application/x-www-form-urlencoded", ""};
    type = kTypes[gen->Uniform(0, 4)];
  }
  if (stream && gen->Chance(0.9)) body = Envelope(body);

  httplib::Request req;
  req.method = "POST";
  req.path = path;
  req.body = body;
  req.set_header("Content-Type", type);
  // As the gRPC calls: a 1 s deadline (WaitMotion would wait 10 min).
  req.set_header("Connect-Timeout-Ms", "1000");
  std::string received;
  if (stream) {
    // A stream is read a little (two messages' worth), then dropped.
    req.content_receiver = [&received](const char* data, size_t n, uint64_t,
                                       uint64_t) {
      received.append(data, n);
      return received.size() < 4096;
    };
  }
  httplib::Result res = impl_->client.send(req);
  if (!res) {
    if (stream && res.error() == httplib::Error::Canceled) {
      *code_out = "stream read";
      impl_->client.stop();
      return "";
    }
    return absl::StrCat(path, ": no answer (", httplib::to_string(res.error()),
                        ")");
  }
  const std::string& answer = stream ? received : res->body;
  *code_out = CodeOf(res->status, answer);
  if (Bad(res->status, answer)) {
    return absl::StrCat(path, " (", type, "): HTTP ", res->status, ": ",
                        answer.substr(0, 400));
  }
  return "";
}

}  // namespace d2delta::fuzz
