#include "d2delta/core/lease.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;

class LeaseTest : public ::testing::Test {
 protected:
  SteppedClock clock_{1000};
  std::vector<int64_t> deadlines_;
  LeaseManager leases_{&clock_, [this](int64_t d) { deadlines_.push_back(d); }};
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
}

TEST_F(LeaseTest, BadRequestsNameTheField) {
  EXPECT_EQ(leases_.Acquire("", 10).status().code(),
            absl::StatusCode::kInvalidArgument);
  const auto z = leases_.Acquire("op", 0);
  EXPECT_EQ(z.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(z.status().message()), HasSubstr("ttl"));
}

}  // namespace
}  // namespace d2delta::core
