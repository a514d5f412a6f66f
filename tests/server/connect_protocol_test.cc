// The Connect protocol's wire format (server/src/http/connect_protocol.h)
// against the protocol's own text (connectrpc.com/docs/protocol): the code
// names and HTTP statuses of its tables, the envelope layout, the error
// JSON with its details, and the codecs round-tripping our messages.

#include "http/connect_protocol.h"

#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <string>

#include "absl/strings/escaping.h"
#include "d2delta/server/status_mapping.h"
#include "d2delta/util/error_info.h"
#include "d2delta/v1/kinematics_service.pb.h"
#include "google/rpc/error_details.pb.h"

namespace d2delta::server::http {
namespace {

using ::testing::HasSubstr;
namespace pb = google::protobuf;

TEST(ConnectProtocolTest, CodesAndHttpStatusesFollowTheProtocolTables) {
  struct Row {
    grpc::StatusCode code;
    const char* name;
    int http;
  };
  // The protocol's "Error Codes" table and its HTTP status mapping.
  const Row rows[] = {
      {grpc::StatusCode::CANCELLED, "canceled", 499},
      {grpc::StatusCode::UNKNOWN, "unknown", 500},
      {grpc::StatusCode::INVALID_ARGUMENT, "invalid_argument", 400},
      {grpc::StatusCode::DEADLINE_EXCEEDED, "deadline_exceeded", 504},
      {grpc::StatusCode::NOT_FOUND, "not_found", 404},
      {grpc::StatusCode::ALREADY_EXISTS, "already_exists", 409},
      {grpc::StatusCode::PERMISSION_DENIED, "permission_denied", 403},
      {grpc::StatusCode::RESOURCE_EXHAUSTED, "resource_exhausted", 429},
      {grpc::StatusCode::FAILED_PRECONDITION, "failed_precondition", 400},
      {grpc::StatusCode::ABORTED, "aborted", 409},
      {grpc::StatusCode::OUT_OF_RANGE, "out_of_range", 400},
      {grpc::StatusCode::UNIMPLEMENTED, "unimplemented", 501},
      {grpc::StatusCode::INTERNAL, "internal", 500},
      {grpc::StatusCode::UNAVAILABLE, "unavailable", 503},
      {grpc::StatusCode::DATA_LOSS, "data_loss", 500},
      {grpc::StatusCode::UNAUTHENTICATED, "unauthenticated", 401},
  };
  for (const Row& r : rows) {
    EXPECT_EQ(ConnectCodeName(r.code), r.name);
    EXPECT_EQ(HttpStatusOf(r.code), r.http) << r.name;
  }
}

TEST(ConnectProtocolTest, AnEnvelopeIsFlagsThenABigEndianLength) {
  const std::string e = Envelope(kFlagEndStream, "abc");
  ASSERT_EQ(e.size(), 8u);
  EXPECT_EQ(e[0], '\x02');
  EXPECT_EQ(e.substr(1, 4), std::string("\0\0\0\x03", 4));
  EXPECT_EQ(e.substr(5), "abc");
  const std::string big = Envelope(0, std::string(0x010203, 'x'));
  EXPECT_EQ(big.substr(1, 4), std::string("\0\x01\x02\x03", 4));

  const auto read = ReadSingleEnvelope(e);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->flags, kFlagEndStream);
  EXPECT_EQ(read->payload, "abc");
}

TEST(ConnectProtocolTest, ABodyThatIsNotExactlyOneEnvelopeIsRefused) {
  for (const std::string& bad :
       {std::string(""), std::string("\0\0\0", 3),
        std::string("\0\0\0\0\x05{}", 7),         // states 5, has 2
        std::string("\0\0\0\0\x01{}", 7),         // states 1, has 2
        std::string("\0\xff\xff\xff\xff", 5)}) {  // 4 GiB stated
    const auto read = ReadSingleEnvelope(bad);
    EXPECT_EQ(read.status().code(), absl::StatusCode::kInvalidArgument)
        << absl::CEscape(bad);
  }
}

TEST(ConnectProtocolTest, ContentTypesChooseTheCodec) {
  EXPECT_EQ(UnaryCodecOf("application/json"), Codec::kJson);
  EXPECT_EQ(UnaryCodecOf("Application/JSON; charset=utf-8"), Codec::kJson);
  EXPECT_EQ(UnaryCodecOf("application/proto"), Codec::kProto);
  EXPECT_EQ(UnaryCodecOf("application/connect+json"), std::nullopt);
  EXPECT_EQ(UnaryCodecOf("text/plain"), std::nullopt);
  EXPECT_EQ(StreamCodecOf("application/connect+json"), Codec::kJson);
  EXPECT_EQ(StreamCodecOf("application/connect+proto"), Codec::kProto);
  EXPECT_EQ(StreamCodecOf("application/json"), std::nullopt);
}

TEST(ConnectProtocolTest, JsonAndBinaryDecodeToTheSameMessage) {
  const pb::Descriptor* type = v1::InverseKinematicsRequest::descriptor();
  v1::InverseKinematicsRequest want;
  want.mutable_tool()->set_x_mm(10);
  want.mutable_tool()->set_y_mm(-150);
  for (const char* json : {R"({"tool":{"x_mm":10,"y_mm":-150}})",
                           R"({"tool":{"xMm":10,"yMm":-150}})"}) {
    const auto bytes = DecodeMessage(Codec::kJson, json, type);
    ASSERT_TRUE(bytes.ok()) << bytes.status();
    v1::InverseKinematicsRequest got;
    ASSERT_TRUE(got.ParseFromString(*bytes));
    EXPECT_EQ(got.SerializeAsString(), want.SerializeAsString()) << json;
  }
  const auto binary =
      DecodeMessage(Codec::kProto, want.SerializeAsString(), type);
  ASSERT_TRUE(binary.ok());
  EXPECT_EQ(*binary, want.SerializeAsString());
  // An empty body is the empty message, in both codecs.
  EXPECT_EQ(DecodeMessage(Codec::kJson, "", type).value(), "");
  EXPECT_EQ(DecodeMessage(Codec::kProto, "", type).value(), "");
}

TEST(ConnectProtocolTest, BadBodiesNameTheTypeAndStayPrintable) {
  const pb::Descriptor* type = v1::InverseKinematicsRequest::descriptor();
  const auto unknown = DecodeMessage(Codec::kJson, R"({"nope":1})", type);
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(unknown.status().message(),
              HasSubstr("d2delta.v1.InverseKinematicsRequest"));
  EXPECT_THAT(unknown.status().message(), HasSubstr("nope"));
  const auto binary = DecodeMessage(Codec::kProto, "\xff\xff\xff", type);
  EXPECT_EQ(binary.status().code(), absl::StatusCode::kInvalidArgument);
  const auto utf8 = DecodeMessage(Codec::kJson, "\xff\xfe{\"tool\"", type);
  ASSERT_EQ(utf8.status().code(), absl::StatusCode::kInvalidArgument);
  for (char c : utf8.status().message()) {
    EXPECT_TRUE(c == '\n' || (c >= 0x20 && c <= 0x7e)) << int(c);
  }
}

TEST(ConnectProtocolTest, ResponsesPrintProtoNamesAndDefaults) {
  v1::InverseKinematicsResponse r;
  r.add_solutions()->mutable_joints()->set_theta1_rad(0.5);
  const auto json = EncodeMessage(Codec::kJson, r.SerializeAsString(),
                                  v1::InverseKinematicsResponse::descriptor());
  ASSERT_TRUE(json.ok());
  EXPECT_THAT(*json, HasSubstr("\"theta1_rad\":0.5"));
  EXPECT_THAT(*json, HasSubstr("\"theta4_rad\":0"));         // a default
  EXPECT_THAT(*json, HasSubstr("\"within_limits\":false"));  // a default
  // And it parses back to the same message.
  v1::InverseKinematicsResponse back;
  ASSERT_TRUE(pb::util::JsonStringToMessage(*json, &back).ok());
  EXPECT_EQ(back.SerializeAsString(), r.SerializeAsString());
}

TEST(ConnectProtocolTest, ErrorsCarryTheirDetailsAsTypeValueAndDebug) {
  const grpc::Status status = ToGrpcStatus(
      util::Error(absl::FailedPreconditionError("the lease is held by alice"),
                  util::kReasonLeaseHeld, {{util::kMetaHolder, "alice"}}));
  pb::Struct e;
  ASSERT_TRUE(pb::util::JsonStringToMessage(ErrorJson(status), &e).ok());
  EXPECT_EQ(e.fields().at("code").string_value(), "failed_precondition");
  EXPECT_EQ(e.fields().at("message").string_value(),
            "the lease is held by alice");
  const pb::ListValue& details = e.fields().at("details").list_value();
  ASSERT_GE(details.values_size(), 1);
  const pb::Struct& info = details.values(0).struct_value();
  EXPECT_EQ(info.fields().at("type").string_value(), "google.rpc.ErrorInfo");
  // "value" is the detail's bytes in base64 (padding dropped).
  std::string bytes;
  std::string value = info.fields().at("value").string_value();
  EXPECT_EQ(value.find('='), std::string::npos);
  while (value.size() % 4 != 0) value.push_back('=');
  ASSERT_TRUE(absl::Base64Unescape(value, &bytes));
  google::rpc::ErrorInfo parsed;
  ASSERT_TRUE(parsed.ParseFromString(bytes));
  EXPECT_EQ(parsed.reason(), "LEASE_HELD");
  EXPECT_EQ(parsed.metadata().at("holder"), "alice");
  const pb::Struct& debug = info.fields().at("debug").struct_value();
  EXPECT_EQ(debug.fields().at("reason").string_value(), "LEASE_HELD");
}

TEST(ConnectProtocolTest, TheEndOfAStreamIsEmptyOrAnError) {
  EXPECT_EQ(EndStreamJson(grpc::Status::OK), "{}");
  pb::Struct end;
  ASSERT_TRUE(pb::util::JsonStringToMessage(
                  EndStreamJson(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                             "shutting down")),
                  &end)
                  .ok());
  EXPECT_EQ(end.fields()
                .at("error")
                .struct_value()
                .fields()
                .at("code")
                .string_value(),
            "unavailable");
}

TEST(ConnectProtocolTest, Base64TakesBothAlphabetsWithOrWithoutPadding) {
  const std::string data = "\xfb\xff\xfe{}";
  std::string standard, url;
  absl::Base64Escape(data, &standard);
  absl::WebSafeBase64Escape(data, &url);
  EXPECT_EQ(DecodeBase64Any(standard), data);
  EXPECT_EQ(DecodeBase64Any(url), data);
  EXPECT_EQ(DecodeBase64Any("!!!"), std::nullopt);
}

}  // namespace
}  // namespace d2delta::server::http
