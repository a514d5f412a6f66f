#ifndef D2DELTA_SERVER_SRC_HTTP_CONNECT_PROTOCOL_H_
#define D2DELTA_SERVER_SRC_HTTP_CONNECT_PROTOCOL_H_

// Internal: the wire format of the Connect protocol
// (connectrpc.com/docs/protocol) that the HTTP listener speaks, free of any
// HTTP library and of gRPC calls, so that it is tested on its own: codes and
// their HTTP statuses, the JSON error body with its details, the streaming
// envelope, and the two codecs (JSON with proto field names, binary proto).

#include <google/protobuf/descriptor.h>
#include <grpcpp/support/status.h>

#include <cstdint>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace d2delta::server::http {

/// Connect's name of a code: "invalid_argument", "unavailable", ...
absl::string_view ConnectCodeName(grpc::StatusCode code);

/// The HTTP status of a unary call that failed with `code` (the protocol's
/// table: invalid_argument 400, unauthenticated 401, not_found 404, ...).
int HttpStatusOf(grpc::StatusCode code);

/// The Connect error of a failed call, as JSON: {"code", "message",
/// "details": [{"type", "value" (base64 of the message), "debug" (the
/// message as JSON)}]}. The details are status.error_details() (a
/// serialized google.rpc.Status, as our handlers send it), so a browser
/// sees the same google.rpc.ErrorInfo (reason, metadata) as a gRPC client.
/// @pre !status.ok()
std::string ErrorJson(const grpc::Status& status);

/// The end-of-stream message of a server stream: {} or {"error": {...}}.
std::string EndStreamJson(const grpc::Status& status);

/// The envelope's flags.
inline constexpr uint8_t kFlagCompressed = 0x01;
inline constexpr uint8_t kFlagEndStream = 0x02;

/// One enveloped message: flags, 4-byte big-endian length, payload.
std::string Envelope(uint8_t flags, absl::string_view payload);

struct EnvelopeView {
  uint8_t flags = 0;
  absl::string_view payload;
};

/// The first envelope of `data` (a streaming request's body).
/// @return INVALID_ARGUMENT when `data` is shorter than its header or than
/// the length it states, or holds more than that one envelope.
absl::StatusOr<EnvelopeView> ReadSingleEnvelope(absl::string_view data);

/// How a message is written on the wire.
enum class Codec { kJson, kProto };

/// The codec of a content type: unary "application/json" (charset utf-8
/// allowed) or "application/proto"; streaming "application/connect+json" or
/// "application/connect+proto". nullopt: not one of them (HTTP 415).
std::optional<Codec> UnaryCodecOf(absl::string_view content_type);
std::optional<Codec> StreamCodecOf(absl::string_view content_type);

/// The request `body` as binary proto of `type`, checked: JSON with proto
/// (or lowerCamel) field names, unknown fields refused; binary parsed.
/// @return INVALID_ARGUMENT naming the type and what is wrong.
absl::StatusOr<std::string> DecodeMessage(
    Codec codec, absl::string_view body,
    const google::protobuf::Descriptor* type);

/// A response `binary` of `type` in `codec` (JSON: proto field names,
/// fields at their default values included, so that plain JSON clients
/// find every field). @return INTERNAL when `binary` does not parse (a bug).
absl::StatusOr<std::string> EncodeMessage(
    Codec codec, const std::string& binary,
    const google::protobuf::Descriptor* type);

/// Base64 (standard or URL alphabet, padding optional), as GET's
/// `message` parameter with base64=1 uses it.
std::optional<std::string> DecodeBase64Any(absl::string_view text);

}  // namespace d2delta::server::http

#endif  // D2DELTA_SERVER_SRC_HTTP_CONNECT_PROTOCOL_H_
