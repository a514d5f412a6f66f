#ifndef D2DELTA_TESTS_FUZZ_HTTP_FUZZ_H_
#define D2DELTA_TESTS_FUZZ_HTTP_FUZZ_H_

// d2fuzz --http: the generated requests sent over d2deltad's HTTP listener
// (the Connect protocol) instead of gRPC, as JSON, as binary proto, as
// JSON with bytes flipped or cut, or with a content type that does not fit;
// server streams enveloped and read a little. A call fails the run when it
// gets HTTP 500, a Connect code "internal" or "unknown", or no answer at
// all (the server died or hung past the client's timeout).

#include <google/protobuf/message.h>

#include <memory>
#include <string>

#include "generator.h"

namespace d2delta::fuzz {

class HttpFuzzClient {
 public:
  /// `host_port`: the HTTP listener ("127.0.0.1:P").
  explicit HttpFuzzClient(const std::string& host_port);
  ~HttpFuzzClient();

  /// One call of `path` with `request` in a form `gen` picks. @return ""
  /// when it passed, else what went wrong (with the HTTP status and body).
  std::string Call(const std::string& path, bool server_streaming,
                   bool client_streaming,
                   const google::protobuf::Message& request, Generator* gen,
                   std::string* code_out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace d2delta::fuzz

#endif  // D2DELTA_TESTS_FUZZ_HTTP_FUZZ_H_
