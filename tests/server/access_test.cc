#include "d2delta/server/access.h"

#include <gmock/gmock.h>
#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/sha256.h"
#include "grpc/health/v1/health.pb.h"

namespace d2delta::server {
namespace {

using ::testing::HasSubstr;

// FIPS 180-2 test vectors: independent of our hashing code.
constexpr char kAbcSha256[] =
    "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
constexpr char kEmptySha256[] =
    "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855";

TEST(RoleTest, NamesRoundTripAndUnknownOnesAreNamed) {
  for (Role r : {Role::kObserver, Role::kOperator, Role::kAdmin}) {
    absl::StatusOr<Role> parsed = ParseRole(RoleName(r));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, r);
  }
  absl::StatusOr<Role> bad = ParseRole("root");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("\"root\""));
  EXPECT_THAT(std::string(bad.status().message()),
              HasSubstr("observer, operator, admin"));
}

std::string Entry(const std::string& name, const std::string& role,
                  const std::string& hash) {
  return absl::StrCat("  - name: ", name, "\n    role: ", role,
                      "\n    sha256: ", hash, "\n");
}

TEST(TokenTableTest, FindsCallersByTheirTokensHash) {
  absl::StatusOr<TokenTable> t = TokenTable::Parse(
      absl::StrCat("tokens:\n", Entry("plc", "operator", kAbcSha256),
                   Entry("viewer", "observer", kEmptySha256)),
      "tokens.yaml");
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->size(), 2u);
  const Caller* plc = t->Find("abc");
  ASSERT_NE(plc, nullptr);
  EXPECT_EQ(plc->name, "plc");
  EXPECT_EQ(plc->role, Role::kOperator);
  EXPECT_EQ(t->Find("abd"), nullptr);
  EXPECT_EQ(t->Find(kAbcSha256), nullptr);  // the hash is not the token
  // Upper-case hex is accepted as the same hash.
  std::string upper = kAbcSha256;
  for (char& c : upper) c = static_cast<char>(std::toupper(c));
  absl::StatusOr<TokenTable> u = TokenTable::Parse(
      absl::StrCat("tokens:\n", Entry("plc", "admin", upper)), "t");
  ASSERT_TRUE(u.ok()) << u.status();
  ASSERT_NE(u->Find("abc"), nullptr);
}

TEST(TokenTableTest, ErrorsNameTheEntryTheKeyAndTheRule) {
  struct Case {
    std::string yaml, expected;
  };
  const std::vector<Case> cases = {
      {absl::StrCat("tokens:\n", Entry("a", "root", kAbcSha256)),
       "t.yaml: tokens[0].role (a): role \"root\" is not known"},
      {absl::StrCat("tokens:\n", Entry("a", "admin", "abc123")),
       "tokens[0].sha256 (a): must be the 64 hex digits"},
      {absl::StrCat("tokens:\n", Entry("a", "admin", std::string(64, 'g'))),
       "tokens[0].sha256 (a)"},
      {absl::StrCat("tokens:\n", Entry("a", "admin", kAbcSha256),
                    Entry("a", "observer", kEmptySha256)),
       "tokens[1].name: \"a\" is already tokens[0]'s name"},
      {absl::StrCat("tokens:\n", Entry("a", "admin", kAbcSha256),
                    Entry("b", "observer", kAbcSha256)),
       "tokens[1].sha256 (b): the same token as another entry"},
      {absl::StrCat("tokens:\n", Entry("", "admin", kAbcSha256)),
       "tokens[0].name: a name is required"},
      {"tokens:\n  - name: a\n    rol: admin\n", "t.yaml: "},
      {"tokens: [\n", "not valid YAML"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<TokenTable> t = TokenTable::Parse(c.yaml, "t.yaml");
    ASSERT_FALSE(t.ok()) << c.yaml;
    EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(t.status().message()), HasSubstr(c.expected))
        << c.yaml;
  }
  EXPECT_EQ(TokenTable::Load("/nonexistent/tokens.yaml").status().code(),
            absl::StatusCode::kNotFound);
}

TEST(MethodRolesTest, EveryServedMethodHasARoleAsSpecified) {
  absl::StatusOr<MethodRoles> roles = MethodRoles::ForAllServices();
  ASSERT_TRUE(roles.ok()) << roles.status();
  // Every method of every service in the pool's d2delta.v1 files.
  size_t methods = 0;
  // (ForAllServices has linked their files into the pool.)
  for (const char* name :
       {"d2delta.v1.RobotService", "d2delta.v1.KinematicsService",
        "d2delta.v1.WorkspaceService", "d2delta.v1.MotionService",
        "d2delta.v1.DebugService", "d2delta.v1.CalibrationService",
        "d2delta.v1.CellService"}) {
    const google::protobuf::ServiceDescriptor* s =
        google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(
            name);
    ASSERT_NE(s, nullptr) << name;
    for (int i = 0; i < s->method_count(); ++i) {
      EXPECT_NE(roles->Required(name, s->method(i)->name()), Role::kNone)
          << s->method(i)->full_name();
      ++methods;
    }
  }
  EXPECT_EQ(roles->size(), methods);
  // Spot checks against the specification (docs/security.md).
  EXPECT_EQ(roles->Required("d2delta.v1.MotionService", "Stop"),
            Role::kObserver);
  EXPECT_EQ(roles->Required("d2delta.v1.MotionService", "StreamState"),
            Role::kObserver);
  EXPECT_EQ(roles->Required("d2delta.v1.MotionService", "MoveLinear"),
            Role::kOperator);
  EXPECT_EQ(roles->Required("d2delta.v1.MotionService", "AcquireLease"),
            Role::kOperator);
  EXPECT_EQ(
      roles->Required("d2delta.v1.CalibrationService", "ApplyCalibration"),
      Role::kAdmin);
  EXPECT_EQ(
      roles->Required("d2delta.v1.KinematicsService", "ForwardKinematics"),
      Role::kObserver);
  EXPECT_EQ(roles->Required("d2delta.v1.MotionService", "NoSuchMethod"),
            Role::kNone);
}

TEST(MethodRolesTest, AServiceWithoutTheOptionIsRefused) {
  // gRPC's health service is in the pool and has no d2delta role.
  const google::protobuf::ServiceDescriptor* health =
      grpc::health::v1::HealthCheckRequest::descriptor()
          ->file()
          ->FindServiceByName("Health");
  ASSERT_NE(health, nullptr);
  absl::StatusOr<MethodRoles> roles = MethodRoles::FromServices({health});
  ASSERT_FALSE(roles.ok());
  EXPECT_EQ(roles.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(roles.status().message()),
              HasSubstr("grpc.health.v1.Health.Check has no"));
}

class AuthorizerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = ::testing::TempDir() + "/access_test_tokens.yaml";
    Write(
        absl::StrCat("tokens:\n", Entry("plc", "operator", kAbcSha256),
                     Entry("viewer", "observer", util::Sha256Hex("v-token"))));
    absl::StatusOr<MethodRoles> roles = MethodRoles::ForAllServices();
    ASSERT_TRUE(roles.ok());
    auth_ = std::make_unique<Authorizer>(*roles, &log_);
  }
  void Write(const std::string& text) {
    std::ofstream out(path_);
    out << text;
  }
  absl::StatusOr<Caller> Call(const std::string& method,
                              std::vector<absl::string_view> header) {
    return auth_->Authorize("d2delta.v1.MotionService", method, header,
                            "ipv4:127.0.0.1:1");
  }

  Logger log_{LogLevel::kError};  // quiet
  std::string path_;
  std::unique_ptr<Authorizer> auth_;
};

TEST_F(AuthorizerTest, OffMeansAnonymousAdminButUnknownMethodsAreRefused) {
  EXPECT_FALSE(auth_->enabled());
  absl::StatusOr<Caller> c = Call("MoveLinear", {});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->name, "anonymous");
  EXPECT_EQ(c->role, Role::kAdmin);
  EXPECT_EQ(Call("Teleport", {}).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(auth_->Reload().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(AuthorizerTest, TokensDecideByRole) {
  ASSERT_TRUE(auth_->Load(path_).ok());
  EXPECT_TRUE(auth_->enabled());
  // No token, malformed headers, unknown tokens: UNAUTHENTICATED.
  for (const std::vector<absl::string_view>& header :
       std::vector<std::vector<absl::string_view>>{
           {},
           {"abc"},
           {"Basic abc"},
           {"Bearer "},
           {"Bearer abd"},
           {"Bearer abc", "Bearer abc"}}) {
    absl::StatusOr<Caller> c = Call("GetMotion", header);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.status().code(), absl::StatusCode::kUnauthenticated);
    EXPECT_THAT(std::string(c.status().message()),
                HasSubstr("d2delta.v1.MotionService/GetMotion"));
    EXPECT_THAT(std::string(c.status().message()),
                ::testing::Not(HasSubstr("abc")));
  }
  EXPECT_EQ(util::ErrorReason(Call("GetMotion", {}).status()), "TOKEN_MISSING");
  EXPECT_EQ(util::ErrorReason(Call("GetMotion", {"Bearer abd"}).status()),
            "TOKEN_INVALID");
  // The operator may move, the observer may only read and stop.
  absl::StatusOr<Caller> plc = Call("MoveLinear", {"Bearer abc"});
  ASSERT_TRUE(plc.ok()) << plc.status();
  EXPECT_EQ(plc->name, "plc");
  EXPECT_TRUE(Call("MoveLinear", {"bearer abc"}).ok());  // scheme: any case
  EXPECT_TRUE(Call("Stop", {"Bearer v-token"}).ok());
  EXPECT_TRUE(Call("StreamState", {"Bearer v-token"}).ok());
  absl::StatusOr<Caller> denied = Call("MoveLinear", {"Bearer v-token"});
  ASSERT_FALSE(denied.ok());
  EXPECT_EQ(denied.status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_THAT(std::string(denied.status().message()),
              HasSubstr("MoveLinear needs the role operator; \"viewer\" is "
                        "observer"));
  EXPECT_EQ(util::ErrorReason(denied.status()), "ROLE_INSUFFICIENT");
  // Nobody below admin applies a calibration.
  EXPECT_EQ(auth_
                ->Authorize("d2delta.v1.CalibrationService", "ApplyCalibration",
                            {"Bearer abc"}, "p")
                .status()
                .code(),
            absl::StatusCode::kPermissionDenied);
}

TEST_F(AuthorizerTest, ReloadSwapsTheTableAndABrokenFileKeepsTheOld) {
  ASSERT_TRUE(auth_->Load(path_).ok());
  Write(
      absl::StrCat("tokens:\n", Entry("plc", "admin", util::Sha256Hex("new"))));
  ASSERT_TRUE(auth_->Reload().ok());
  EXPECT_EQ(Call("GetMotion", {"Bearer abc"}).status().code(),
            absl::StatusCode::kUnauthenticated);  // revoked
  absl::StatusOr<Caller> c = Call("MoveLinear", {"Bearer new"});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->role, Role::kAdmin);
  Write("tokens:\n  - name: x\n    role: god\n");
  absl::Status broken = auth_->Reload();
  EXPECT_EQ(broken.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Call("MoveLinear", {"Bearer new"}).ok());  // still in force
  std::remove(path_.c_str());
  EXPECT_EQ(auth_->Reload().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(Call("MoveLinear", {"Bearer new"}).ok());
}

}  // namespace
}  // namespace d2delta::server
