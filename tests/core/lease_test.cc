#include "d2delta/core/lease.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "d2delta/util/error_info.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;

class LeaseTest : public ::testing::Test {
 protected:
  SteppedClock clock_{1000};
  std::vector<int64_t> deadlines_;
  std::vector<uint64_t> generations_;
  LeaseManager leases_{&clock_, [this](int64_t d, uint64_t g) {
                         deadlines_.push_back(d);
                         generations_.push_back(g);
                       }};
};

TEST_F(LeaseTest, OneHolderAtATimeAndOthersAreToldWho) {
  auto a = leases_.Acquire("cell-hmi", 500'000'000).value();
  EXPECT_TRUE(leases_.Check(a.lease_id).ok());
  auto b = leases_.Acquire("notebook", 500'000'000);
  ASSERT_EQ(b.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(b.status().message()), HasSubstr("'cell-hmi'"));
  const absl::Status c = leases_.Check("forged");
  EXPECT_EQ(c.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(c.message()), HasSubstr("held by 'cell-hmi'"));
  ASSERT_EQ(deadlines_.size(), 1u);
  EXPECT_EQ(deadlines_[0], 1000 + 500'000'000);
}

// An admin's take-over: a new lease and generation at once (the old
// holder's motion stops), the old id told who took it; with nobody holding
// it, a plain acquire.
TEST_F(LeaseTest, ATakeOverEndsTheOldLeaseAndNamesWhoTookIt) {
  auto a = leases_.Acquire("cell-hmi", 500'000'000).value();
  std::string previous;
  auto b = leases_.TakeOver("admin@cell3", 500'000'000, &previous).value();
  EXPECT_EQ(previous, "cell-hmi");
  EXPECT_EQ(b.holder, "admin@cell3");
  EXPECT_NE(b.lease_id, a.lease_id);
  EXPECT_GT(b.generation, a.generation);
  ASSERT_EQ(generations_.size(), 2u);
  EXPECT_EQ(generations_.back(), b.generation);
  EXPECT_TRUE(leases_.Check(b.lease_id).ok());
  for (const absl::Status& s :
       {leases_.Check(a.lease_id), leases_.Renew(a.lease_id).status(),
        leases_.Release(a.lease_id)}) {
    EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_EQ(util::ErrorReason(s), util::kReasonLeaseTaken);
    EXPECT_EQ(util::ErrorMetadata(s).at(util::kMetaHolder), "admin@cell3");
    EXPECT_THAT(std::string(s.message()), HasSubstr("taken over by"));
  }
  // The new holder is untouched by the old one's attempts.
  EXPECT_TRUE(leases_.Check(b.lease_id).ok());
  ASSERT_TRUE(leases_.Release(b.lease_id).ok());
  auto c = leases_.TakeOver("admin@cell3", 500'000'000, &previous).value();
  EXPECT_EQ(previous, "");
  EXPECT_TRUE(leases_.Check(c.lease_id).ok());
  EXPECT_EQ(leases_.TakeOver("", 500'000'000, &previous).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(LeaseTest, HeartbeatsKeepItLapseFreesIt) {
  auto a = leases_.Acquire("op", 100).value();
  clock_.AdvanceNs(80);
  ASSERT_TRUE(leases_.Renew(a.lease_id).ok());
  EXPECT_EQ(deadlines_.back(), clock_.NowNs() + 100);
  clock_.AdvanceNs(80);
  EXPECT_TRUE(leases_.Check(a.lease_id).ok());  // renewed: 160 < 180
  clock_.AdvanceNs(21);
  const absl::Status lapsed = leases_.Check(a.lease_id);
  EXPECT_EQ(lapsed.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(lapsed.message()), HasSubstr("lapsed"));
  EXPECT_FALSE(leases_.Renew(a.lease_id).ok());
  EXPECT_TRUE(leases_.Acquire("other", 100).ok());
}

TEST_F(LeaseTest, ReleaseStopsMotionAndFreesTheLease) {
  auto a = leases_.Acquire("op", 1'000'000).value();
  clock_.AdvanceNs(5);
  ASSERT_TRUE(leases_.Release(a.lease_id).ok());
  EXPECT_EQ(deadlines_.back(), clock_.NowNs());  // "stop now"
  EXPECT_FALSE(leases_.Current().has_value());
  EXPECT_EQ(leases_.Release(a.lease_id).code(),
            absl::StatusCode::kFailedPrecondition);
  auto b = leases_.Acquire("op2", 10).value();
  EXPECT_NE(a.lease_id, b.lease_id);
  // Acquire, release and acquire again: three different generations, so a
  // motion of the first lease cannot run on under the second.
  ASSERT_EQ(generations_.size(), 3u);
  EXPECT_LT(generations_[0], generations_[1]);
  EXPECT_LT(generations_[1], generations_[2]);
  EXPECT_EQ(b.generation, generations_[2]);
}

TEST_F(LeaseTest, BadRequestsNameTheField) {
  EXPECT_EQ(leases_.Acquire("", 10).status().code(),
            absl::StatusCode::kInvalidArgument);
  const auto z = leases_.Acquire("op", 0);
  EXPECT_EQ(z.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(z.status().message()), HasSubstr("ttl"));
  // A dead client must lapse: no lease for centuries.
  EXPECT_EQ(leases_.Acquire("op", LeaseManager::kMaxTtlNs + 1).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace d2delta::core
