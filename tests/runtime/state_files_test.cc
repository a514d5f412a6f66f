// The state directory as today's server wrote it keeps loading: the files
// in data/state_da16731 were written by d2deltad built at commit da16731
// (before the runtime layer existed) through d2ctl: points "home" (joints
// -0.5, 0.5 rad) and "pick" (TCP 10, -160 mm), frame "tray" (20, -150 mm,
// 0.25 rad), tool offset (1.5, -2) mm, and the geometry L1 = 58.1,
// L2 = 151.5 mm, theta1 offset 0.002 rad applied twice ("fixture v1",
// "fixture v2"). The truth is what was taught, not what the code computes.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "d2delta/runtime/cell_store.h"
#include "d2delta/runtime/config.h"
#include "d2delta/runtime/geometry_store.h"
#include "d2delta/runtime/geometry_versions.h"

namespace d2delta::runtime {
namespace {

namespace fs = std::filesystem;

class StateFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("d2delta-state-files-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::copy(fs::path(D2DELTA_RUNTIME_TEST_DATA) / "state_da16731", dir_,
             fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
};

TEST_F(StateFilesTest, CellDataLoadsAsTaught) {
  absl::StatusOr<std::unique_ptr<CellStore>> store = CellStore::Open(dir_);
  ASSERT_TRUE(store.ok()) << store.status();
  const std::shared_ptr<const CellData> cell = (*store)->Snapshot();
  ASSERT_EQ(cell->points.size(), 2u);
  const TaughtPointRecord& home = cell->points.at("home");
  EXPECT_EQ(home.joints.theta1_rad, -0.5);
  EXPECT_EQ(home.joints.theta4_rad, 0.5);
  // Symmetric joints on the symmetric nominal robot: o on the y axis.
  EXPECT_NEAR(home.tool.x_mm, 0.0, 1e-9);
  const TaughtPointRecord& pick = cell->points.at("pick");
  EXPECT_NEAR(pick.tool.x_mm, 10.0, 1e-9);
  EXPECT_NEAR(pick.tool.y_mm, -160.0, 1e-9);
  EXPECT_GT(pick.create_unix_ns, home.create_unix_ns);
  ASSERT_EQ(cell->frames.size(), 1u);
  const core::WorkFrame& tray = cell->frames.at("tray");
  EXPECT_EQ(tray.x_mm, 20.0);
  EXPECT_EQ(tray.y_mm, -150.0);
  EXPECT_EQ(tray.rotation_rad, 0.25);
  EXPECT_EQ(cell->tool_offset.x_mm, 1.5);
  EXPECT_EQ(cell->tool_offset.y_mm, -2.0);
}

TEST_F(StateFilesTest, AppliedGeometryAndItsVersionsLoad) {
  ConfigOverrides overrides;
  overrides.state_dir = dir_.string();
  absl::StatusOr<ServerSettings> s =
      ResolveSettings(config::v1::ServerConfig(), overrides, "test");
  ASSERT_TRUE(s.ok()) << s.status();
  // geometry.json overrides the nominal geometry.
  EXPECT_EQ(s->geometry.spec().l1_mm, 58.1);
  EXPECT_EQ(s->geometry.spec().l2_mm, 151.5);
  EXPECT_EQ(s->geometry.spec().theta1_offset_rad, 0.002);
  EXPECT_EQ(s->nominal_geometry.spec().l1_mm, 57.927);
  EXPECT_EQ(s->geometry_source, (dir_ / "geometry.json").string());

  GeometryStore store(s->geometry, s->geometry_source);
  GeometryVersions versions(s->state_dir, s->nominal_geometry.spec(), &store);
  const std::vector<GeometryVersion> list = versions.List();
  ASSERT_GE(list.size(), 2u);
  const GeometryVersion& v2 = list.back();
  EXPECT_EQ(v2.version, 2);
  EXPECT_EQ(v2.source, "fixture v2");
  EXPECT_EQ(v2.spec.l1_mm, 58.1);
  EXPECT_EQ(v2.spec.theta1_offset_rad, 0.002);
  EXPECT_EQ(list[list.size() - 2].source, "fixture v1");
  // Both versions hold the geometry in use: the newest is current.
  EXPECT_EQ(versions.current(), 2);
}

}  // namespace
}  // namespace d2delta::runtime
