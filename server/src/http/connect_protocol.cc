#include "http/connect_protocol.h"

#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <memory>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "google/rpc/status.pb.h"

namespace d2delta::server::http {
namespace {

namespace pb = google::protobuf;

std::unique_ptr<pb::Message> NewMessage(const pb::Descriptor* type) {
  const pb::Message* prototype =
      pb::MessageFactory::generated_factory()->GetPrototype(type);
  return std::unique_ptr<pb::Message>(prototype->New());
}

// The media type without parameters, lower case.
std::string MediaType(absl::string_view content_type) {
  const size_t semicolon = content_type.find(';');
  return absl::AsciiStrToLower(
      absl::StripAsciiWhitespace(content_type.substr(0, semicolon)));
}

// A detail in Connect's form; "debug" only for types this binary knows.
pb::Value DetailValue(const pb::Any& any) {
  pb::Value v;
  pb::Struct& s = *v.mutable_struct_value();
  const absl::string_view url = any.type_url();
  const absl::string_view type = url.substr(url.rfind('/') + 1);
  (*s.mutable_fields())["type"].set_string_value(std::string(type));
  std::string value = absl::Base64Escape(any.value());
  while (!value.empty() && value.back() == '=') value.pop_back();
  (*s.mutable_fields())["value"].set_string_value(value);
  if (const pb::Descriptor* d =
          pb::DescriptorPool::generated_pool()->FindMessageTypeByName(
              std::string(type))) {
    std::unique_ptr<pb::Message> m = NewMessage(d);
    std::string json;
    pb::Struct debug;
    if (m->ParseFromString(any.value()) &&
        pb::util::MessageToJsonString(*m, &json).ok() &&
        pb::util::JsonStringToMessage(json, &debug).ok()) {
      *(*s.mutable_fields())["debug"].mutable_struct_value() = debug;
    }
  }
  return v;
}

pb::Struct ErrorStruct(const grpc::Status& status) {
  pb::Struct e;
  (*e.mutable_fields())["code"].set_string_value(
      std::string(ConnectCodeName(status.error_code())));
  (*e.mutable_fields())["message"].set_string_value(status.error_message());
  google::rpc::Status details;
  if (!status.error_details().empty() &&
      details.ParseFromString(status.error_details()) &&
      details.details_size() > 0) {
    pb::ListValue* list = (*e.mutable_fields())["details"].mutable_list_value();
    for (const pb::Any& any : details.details()) {
      *list->add_values() = DetailValue(any);
    }
  }
  return e;
}

std::string ToJson(const pb::Message& m) {
  std::string json;
  // A Struct always converts.
  (void)pb::util::MessageToJsonString(m, &json);
  return json;
}

}  // namespace

absl::string_view ConnectCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "ok";
    case grpc::StatusCode::CANCELLED:
      return "canceled";
    case grpc::StatusCode::UNKNOWN:
      return "unknown";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "invalid_argument";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "deadline_exceeded";
    case grpc::StatusCode::NOT_FOUND:
      return "not_found";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "already_exists";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "permission_denied";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "resource_exhausted";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "failed_precondition";
    case grpc::StatusCode::ABORTED:
      return "aborted";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "out_of_range";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "unimplemented";
    case grpc::StatusCode::INTERNAL:
      return "internal";
    case grpc::StatusCode::UNAVAILABLE:
      return "unavailable";
    case grpc::StatusCode::DATA_LOSS:
      return "data_loss";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "unauthenticated";
    default:
      return "unknown";
  }
}

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return 200;
    case grpc::StatusCode::CANCELLED:
      return 499;
    case grpc::StatusCode::INVALID_ARGUMENT:
      return 400;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
      return 409;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return 400;
    case grpc::StatusCode::ABORTED:
      return 409;
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::UNIMPLEMENTED:
      return 501;
    case grpc::StatusCode::UNAVAILABLE:
      return 503;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    default:
      return 500;  // unknown, internal, data_loss
  }
}

std::string ErrorJson(const grpc::Status& status) {
  return ToJson(ErrorStruct(status));
}

std::string EndStreamJson(const grpc::Status& status) {
  pb::Struct end;
  if (!status.ok()) {
    *(*end.mutable_fields())["error"].mutable_struct_value() =
        ErrorStruct(status);
  }
  return ToJson(end);
}

std::string Envelope(uint8_t flags, absl::string_view payload) {
  std::string out;
  out.reserve(5 + payload.size());
  const uint32_t n = static_cast<uint32_t>(payload.size());
  out.push_back(static_cast<char>(flags));
  out.push_back(static_cast<char>((n >> 24) & 0xff));
  out.push_back(static_cast<char>((n >> 16) & 0xff));
  out.push_back(static_cast<char>((n >> 8) & 0xff));
  out.push_back(static_cast<char>(n & 0xff));
  out.append(payload.data(), payload.size());
  return out;
}

absl::StatusOr<EnvelopeView> ReadSingleEnvelope(absl::string_view data) {
  if (data.size() < 5) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a streaming request's body is one enveloped message (5-byte "
        "header: flags, big-endian length); got ",
        data.size(), " bytes"));
  }
  const auto byte = [&](int i) {
    return static_cast<uint32_t>(static_cast<unsigned char>(data[i]));
  };
  const uint32_t n =
      (byte(1) << 24) | (byte(2) << 16) | (byte(3) << 8) | byte(4);
  if (data.size() - 5 != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the envelope states ", n, " bytes of message but the body has ",
        data.size() - 5,
        " after the header (a server stream takes exactly one message)"));
  }
  return EnvelopeView{static_cast<uint8_t>(byte(0)), data.substr(5)};
}

std::optional<Codec> UnaryCodecOf(absl::string_view content_type) {
  const std::string t = MediaType(content_type);
  if (t == "application/json") return Codec::kJson;
  if (t == "application/proto") return Codec::kProto;
  return std::nullopt;
}

std::optional<Codec> StreamCodecOf(absl::string_view content_type) {
  const std::string t = MediaType(content_type);
  if (t == "application/connect+json") return Codec::kJson;
  if (t == "application/connect+proto") return Codec::kProto;
  return std::nullopt;
}

absl::StatusOr<std::string> DecodeMessage(Codec codec, absl::string_view body,
                                          const pb::Descriptor* type) {
  std::unique_ptr<pb::Message> m = NewMessage(type);
  if (codec == Codec::kProto) {
    if (!m->ParseFromArray(body.data(), static_cast<int>(body.size()))) {
      return absl::InvalidArgumentError(
          absl::StrCat("the body is not a serialized ", type->full_name(), " (",
                       body.size(), " bytes)"));
    }
    // Re-serialized: the handler then parses exactly what we checked.
    return m->SerializeAsString();
  }
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const std::string json = body.empty() ? "{}" : std::string(body);
  const auto parsed = pb::util::JsonStringToMessage(json, m.get(), options);
  if (!parsed.ok()) {
    // The parser quotes the body, which may not be UTF-8: only printable
    // ASCII goes into the message (and from there into proto strings).
    std::string why(parsed.message());
    for (char& ch : why) {
      if (ch != '\n' && (ch < 0x20 || ch > 0x7e)) ch = '?';
    }
    return absl::InvalidArgumentError(
        absl::StrCat("the body is not ", type->full_name(), " as JSON: ", why));
  }
  return m->SerializeAsString();
}

absl::StatusOr<std::string> EncodeMessage(Codec codec,
                                          const std::string& binary,
                                          const pb::Descriptor* type) {
  if (codec == Codec::kProto) return binary;
  std::unique_ptr<pb::Message> m = NewMessage(type);
  if (!m->ParseFromString(binary)) {
    return absl::InternalError(
        absl::StrCat("the handler's answer is not a ", type->full_name()));
  }
  pb::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json;
  const auto printed = pb::util::MessageToJsonString(*m, &json, options);
  if (!printed.ok()) {
    return absl::InternalError(
        absl::StrCat("cannot print ", type->full_name(),
                     " as JSON: ", std::string(printed.message())));
  }
  return json;
}

std::optional<std::string> DecodeBase64Any(absl::string_view text) {
  std::string out;
  std::string s(text);
  for (char& c : s) {
    if (c == '-') c = '+';
    if (c == '_') c = '/';
  }
  while (s.size() % 4 != 0) s.push_back('=');
  if (!absl::Base64Unescape(s, &out)) return std::nullopt;
  return out;
}

}  // namespace d2delta::server::http
