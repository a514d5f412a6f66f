#include "d2delta/server/status_mapping.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "d2delta/v1/error_reason.pb.h"
#include "google/rpc/error_details.pb.h"

namespace d2delta::server {
namespace {

// Every reason constant the code attaches (util/error_info.h), checked
// against the API's list of record (error_reason.proto): a typo in either
// would make the server send a reason no client knows.
const std::vector<std::string>& CodeReasons() {
  static const auto* reasons = new std::vector<std::string>{
      util::kReasonNotFinite,          util::kReasonInvalidValue,
      util::kReasonBeyondReach,        util::kReasonJointLimit,
      util::kReasonAssemblyMode,       util::kReasonDoesNotAssemble,
      util::kReasonSingularity,        util::kReasonInvalidGeometry,
      util::kReasonNameTaken,          util::kReasonUnknownName,
      util::kReasonLimitExceeded,      util::kReasonUnknownId,
      util::kReasonLeaseRequired,      util::kReasonLeaseHeld,
      util::kReasonLeaseExpired,       util::kReasonLeaseTaken,
      util::kReasonNotEnabled,         util::kReasonControllerFault,
      util::kReasonControllerStopping, util::kReasonMotionRunning,
      util::kReasonJogRunning,         util::kReasonNotAtPathStart,
      util::kReasonNotReferenced,      util::kReasonEmergencyStopActive,
      util::kReasonFaultPersists,      util::kReasonNoFault,
      util::kReasonBackendRefused,     util::kReasonStateChangeTimeout,
      util::kReasonChangeUnderMotion,  util::kReasonFeedbackLost,
      util::kReasonInterrupted,        util::kReasonDeadmanTimeout,
      util::kReasonRequestIdReused,    util::kReasonRequestInProgress,
      util::kReasonDeadlinePassed,     util::kReasonCallerCancelled,
      util::kReasonShuttingDown,       util::kReasonTooManyStreams,
      util::kReasonResourceLimit,      util::kReasonNotSupported,
      util::kReasonTokenMissing,       util::kReasonTokenInvalid,
      util::kReasonRoleInsufficient,   util::kReasonCalibrationNotApplicable,
      util::kReasonInternalError,
  };
  return *reasons;
}

google::rpc::ErrorInfo InfoOf(const absl::Status& status) {
  const google::rpc::Status details = ToRpcStatus(status);
  for (const auto& any : details.details()) {
    google::rpc::ErrorInfo info;
    if (any.UnpackTo(&info)) return info;
  }
  ADD_FAILURE() << "no ErrorInfo in " << details.ShortDebugString();
  return {};
}

TEST(StatusMappingTest, TheCodesReasonsAndTheApisEnumAreTheSameList) {
  std::set<std::string> from_code(CodeReasons().begin(), CodeReasons().end());
  EXPECT_EQ(from_code.size(), CodeReasons().size()) << "a constant twice";
  std::set<std::string> from_enum;
  const auto* e = v1::ErrorReason_descriptor();
  for (int i = 0; i < e->value_count(); ++i) {
    const std::string name = e->value(i)->name();
    ASSERT_EQ(name.rfind("ERROR_REASON_", 0), 0u) << name;
    if (e->value(i)->number() == 0) continue;
    from_enum.insert(name.substr(13));
  }
  EXPECT_EQ(from_code, from_enum);
  for (const std::string& r : from_code) EXPECT_TRUE(IsErrorReason(r)) << r;
}

TEST(StatusMappingTest, AReasonAndItsFactsReachTheErrorInfo) {
  const absl::Status s = util::Error(
      absl::FailedPreconditionError("the lease is held by 'alice'"),
      util::kReasonLeaseHeld, {{util::kMetaHolder, "alice"}}, "lease_id");
  const google::rpc::ErrorInfo info = InfoOf(s);
  EXPECT_EQ(info.reason(), "LEASE_HELD");
  EXPECT_EQ(info.domain(), "d2delta.v1");
  EXPECT_EQ(info.metadata().at("holder"), "alice");
  EXPECT_EQ(info.metadata().at("field"), "lease_id");
  // Kept through a field prefix and a new message.
  const absl::Status moved =
      util::WithMessage(util::WithFieldPrefix(s, "request"), "another message");
  const google::rpc::ErrorInfo again = InfoOf(moved);
  EXPECT_EQ(again.reason(), "LEASE_HELD");
  EXPECT_EQ(again.metadata().at("holder"), "alice");
  EXPECT_EQ(again.metadata().at("field"), "request.lease_id");
  EXPECT_EQ(moved.message(), "another message");
}

// A status without a reason (or with one the API does not list) still gets
// a value of the enum, chosen by code, and never the code's bare name.
TEST(StatusMappingTest, EveryCodeGetsAnApiReasonNeverItsOwnName) {
  for (int c = 1; c <= 16; ++c) {
    const auto code = static_cast<absl::StatusCode>(c);
    const std::string code_name = absl::StatusCodeToString(code);
    for (const std::string& attached :
         {std::string(), code_name, std::string("NOT_A_REASON")}) {
      absl::Status s(code, "something failed");
      if (!attached.empty()) s = util::WithErrorInfo(s, attached);
      const std::string reason = InfoOf(s).reason();
      EXPECT_TRUE(IsErrorReason(reason))
          << code_name << " with '" << attached << "' -> " << reason;
      EXPECT_NE(reason, code_name);
    }
  }
  EXPECT_FALSE(IsErrorReason(""));
  EXPECT_FALSE(IsErrorReason("UNSPECIFIED"));
  EXPECT_FALSE(IsErrorReason("FAILED_PRECONDITION"));
}

}  // namespace
}  // namespace d2delta::server
