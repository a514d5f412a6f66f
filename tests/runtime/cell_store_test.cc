#include "d2delta/runtime/cell_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "d2delta/util/error_info.h"

namespace d2delta::runtime {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string FreshDir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::unique_ptr<CellStore> OpenOk(const std::string& dir) {
  absl::StatusOr<std::unique_ptr<CellStore>> s = CellStore::Open(dir);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : nullptr;
}

TaughtPointRecord Pose(double t1, double t4) {
  TaughtPointRecord p;
  p.joints = {t1, t4};
  p.tool = {t1 * 10, -150 + t4};
  p.create_unix_ns = 1'797'000'000'123'456'789;
  return p;
}

// What a restart loads is what was stored, bit for bit (JSON keeps doubles
// exactly), and the file is replaced whole (no temporary left behind).
TEST(CellStoreTest, EverythingSurvivesAReopen) {
  const std::string dir = FreshDir("d2cell-reopen");
  {
    auto store = OpenOk(dir);
    ASSERT_TRUE(store->Snapshot()->points.empty());
    ASSERT_TRUE(store->PutPoint("pick", Pose(0.1, -0.2), false).ok());
    ASSERT_TRUE(store->PutPoint("place", Pose(0.3, 0.1), false).ok());
    ASSERT_TRUE(store->PutFrame("conveyor", {12.5, -160.0, 0.3}, false).ok());
    ASSERT_TRUE(store->SetToolOffset({0.1 + 0.2, -7.0}).ok());
    ASSERT_TRUE(store->RenamePoint("place", "drop").ok());
  }
  EXPECT_FALSE(fs::exists(dir + "/cell.json.tmp"));
  auto again = OpenOk(dir);
  const auto d = again->Snapshot();
  ASSERT_EQ(d->points.size(), 2u);
  EXPECT_EQ(d->points.count("place"), 0u);
  const TaughtPointRecord& drop = d->points.at("drop");
  EXPECT_EQ(drop.joints.theta1_rad, 0.3);
  EXPECT_EQ(drop.joints.theta4_rad, 0.1);
  EXPECT_EQ(drop.tool.x_mm, 3.0);
  EXPECT_EQ(drop.create_unix_ns, 1'797'000'000'123'456'789);
  const core::WorkFrame f = d->frames.at("conveyor");
  EXPECT_EQ(f.x_mm, 12.5);
  EXPECT_EQ(f.rotation_rad, 0.3);
  EXPECT_EQ(d->tool_offset.x_mm, 0.1 + 0.2);  // not rounded on the way
  EXPECT_EQ(d->tool_offset.y_mm, -7.0);
}

TEST(CellStoreTest, NamesAreCheckedAndNeverSilentlyOverwritten) {
  auto store = OpenOk(FreshDir("d2cell-names"));
  ASSERT_TRUE(store->PutPoint("pick", Pose(0.1, 0.1), false).ok());
  const absl::Status again = store->PutPoint("pick", Pose(0.2, 0.2), false);
  EXPECT_EQ(again.code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(std::string(again.message()), HasSubstr("replace"));
  EXPECT_EQ(util::ErrorField(again), "point_id");
  EXPECT_EQ(util::ErrorReason(again), util::kReasonNameTaken);
  EXPECT_EQ(store->Snapshot()->points.at("pick").joints.theta1_rad, 0.1);
  ASSERT_TRUE(store->PutPoint("pick", Pose(0.2, 0.2), true).ok());
  EXPECT_EQ(store->Snapshot()->points.at("pick").joints.theta1_rad, 0.2);
  EXPECT_EQ(store->PutPoint("Pick", Pose(0, 0), false).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->PutPoint("nan", Pose(NAN, 0), false).code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(store->PutPoint("place", Pose(0.3, 0.3), false).ok());
  EXPECT_EQ(store->RenamePoint("pick", "place").status().code(),
            absl::StatusCode::kAlreadyExists);
  const absl::Status missing = store->RenamePoint("nope", "x").status();
  EXPECT_EQ(missing.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(missing.message()),
              HasSubstr("no taught point \"nope\" (known: pick, place)"));
  EXPECT_EQ(store->DeletePoint("nope").code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(store->DeletePoint("pick").ok());
  EXPECT_EQ(store->Snapshot()->points.count("pick"), 0u);
  EXPECT_EQ(store->PutFrame("f", {0, 0, NAN}, false).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->DeleteFrame("f").code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->SetToolOffset({5000, 0}).code(),
            absl::StatusCode::kInvalidArgument);
}

// A snapshot taken before a change keeps its view (a running call is not
// changed under it).
TEST(CellStoreTest, SnapshotsAreImmutable) {
  auto store = OpenOk(FreshDir("d2cell-snap"));
  ASSERT_TRUE(store->SetToolOffset({1, 2}).ok());
  const auto before = store->Snapshot();
  ASSERT_TRUE(store->SetToolOffset({3, 4}).ok());
  EXPECT_EQ(before->tool_offset.x_mm, 1.0);
  EXPECT_EQ(store->Snapshot()->tool_offset.x_mm, 3.0);
}

// A damaged file stops the start (DATA_LOSS naming it) instead of starting
// empty and overwriting the taught points at the next change.
TEST(CellStoreTest, ADamagedFileIsRefusedNotReplaced) {
  const std::string dir = FreshDir("d2cell-damaged");
  { std::ofstream(dir + "/cell.json") << "{\"points\": [{\"point_id\": "; }
  absl::StatusOr<std::unique_ptr<CellStore>> s = CellStore::Open(dir);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(s.status().message()), HasSubstr(dir + "/cell.json"));
  {
    std::ofstream(dir + "/cell.json")
        << R"({"frames": [{"frame_id": "a", "rotation_rad": 9}]})";
  }
  s = CellStore::Open(dir);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(s.status().message()),
              HasSubstr("frames[0].rotation_rad = 9"));
}

// A failed write changes nothing: not the file, not what callers see.
TEST(CellStoreTest, AFailedWriteChangesNothing) {
  const std::string dir = FreshDir("d2cell-fail");
  auto store = OpenOk(dir);
  ASSERT_TRUE(store->PutPoint("pick", Pose(0.1, 0.1), false).ok());
  // The temporary's name taken by a directory: open() fails, even as root.
  fs::create_directories(dir + "/cell.json.tmp");
  const absl::Status s = store->PutPoint("place", Pose(0.2, 0.2), false);
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  EXPECT_THAT(std::string(s.message()), HasSubstr("cell.json.tmp"));
  EXPECT_EQ(store->Snapshot()->points.count("place"), 0u);
  fs::remove_all(dir + "/cell.json.tmp");
  auto reopened = OpenOk(dir);
  EXPECT_EQ(reopened->Snapshot()->points.size(), 1u);
}

}  // namespace
}  // namespace d2delta::runtime
