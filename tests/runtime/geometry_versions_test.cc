// GeometryVersions and KinematicsSelfTest: applying a calibrated geometry,
// rolling back, and what a restart reads. The truth is the geometry that
// was applied (the spec passed in) and what the server's start-up reads
// back from the state directory (ResolveSettings), never the versions'
// own view alone; a failed apply leaves the store, the list and the files
// as they were.

#include "d2delta/runtime/geometry_versions.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "d2delta/runtime/config.h"
#include "d2delta/runtime/geometry_store.h"

namespace d2delta::runtime {
namespace {

namespace fs = std::filesystem;

core::GeometrySpec Calibrated(double dl1_mm, double offset1_rad) {
  core::GeometrySpec spec;
  spec.l1_mm += dl1_mm;
  spec.theta1_offset_rad = offset1_rad;
  return spec;
}

class GeometryVersionsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("d2delta-geometry-versions-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // What a server starting on dir_ would use.
  core::GeometrySpec GeometryAtStart() const {
    ConfigOverrides overrides;
    overrides.state_dir = dir_.string();
    absl::StatusOr<ServerSettings> s =
        ResolveSettings(config::v1::ServerConfig(), overrides, "test");
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? s->geometry.spec() : core::GeometrySpec();
  }
  int VersionFiles() const {
    if (!fs::exists(dir_ / "calibrations")) return 0;
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_ / "calibrations")) {
      n += e.path().extension() == ".json" ? 1 : 0;
    }
    return n;
  }

  fs::path dir_;
  GeometryStore store_{core::RobotGeometry::Default(), "nominal"};
};

TEST_F(GeometryVersionsTest, ApplySwitchesTheStoreAndSurvivesARestart) {
  GeometryVersions versions(dir_.string(), core::GeometrySpec(), &store_);
  ASSERT_EQ(versions.List().size(), 1u);  // only the nominal, version 0
  EXPECT_EQ(versions.current(), 0);
  const auto before = store_.Get();  // a running call's snapshot

  const core::GeometrySpec fitted = Calibrated(0.4, 0.003);
  absl::StatusOr<GeometryVersion> v1 = versions.Apply(fitted, "job 1");
  ASSERT_TRUE(v1.ok()) << v1.status();
  EXPECT_EQ(v1->version, 1);
  EXPECT_EQ(v1->source, "job 1");
  EXPECT_EQ(store_.Get()->spec().l1_mm, fitted.l1_mm);
  EXPECT_EQ(store_.Get()->spec().theta1_offset_rad, 0.003);
  EXPECT_NE(store_.source().find("v1: job 1"), std::string::npos)
      << store_.source();
  // The running call keeps the geometry it started with.
  EXPECT_EQ(before->spec().l1_mm, core::GeometrySpec().l1_mm);
  EXPECT_EQ(versions.current(), 1);
  EXPECT_EQ(VersionFiles(), 1);

  // A restart uses the applied geometry and knows its version.
  const core::GeometrySpec at_start = GeometryAtStart();
  EXPECT_EQ(at_start.l1_mm, fitted.l1_mm);
  EXPECT_EQ(at_start.theta1_offset_rad, 0.003);
  GeometryStore restarted(core::RobotGeometry::Create(at_start).value(), "");
  GeometryVersions again(dir_.string(), core::GeometrySpec(), &restarted);
  ASSERT_EQ(again.List().size(), 2u);
  EXPECT_EQ(again.List()[1].source, "job 1");
  EXPECT_EQ(again.List()[1].spec.l1_mm, fitted.l1_mm);
  EXPECT_EQ(again.current(), 1);
}

TEST_F(GeometryVersionsTest, RollbackReappliesAnEarlierVersionAsANewOne) {
  GeometryVersions versions(dir_.string(), core::GeometrySpec(), &store_);
  const core::GeometrySpec a = Calibrated(0.4, 0.0);
  const core::GeometrySpec b = Calibrated(-0.3, 0.002);
  ASSERT_TRUE(versions.Apply(a, "job 1").ok());
  ASSERT_TRUE(versions.Apply(b, "job 2").ok());
  EXPECT_EQ(GeometryAtStart().l1_mm, b.l1_mm);

  absl::StatusOr<GeometryVersion> v3 = versions.Rollback(1);
  ASSERT_TRUE(v3.ok()) << v3.status();
  EXPECT_EQ(v3->version, 3);
  EXPECT_EQ(v3->source, "rollback to v1");
  EXPECT_EQ(store_.Get()->spec().l1_mm, a.l1_mm);
  EXPECT_EQ(GeometryAtStart().l1_mm, a.l1_mm);
  EXPECT_EQ(versions.current(), 3);

  // Version 0: the configuration's nominal geometry.
  absl::StatusOr<GeometryVersion> v4 = versions.Rollback(0);
  ASSERT_TRUE(v4.ok()) << v4.status();
  EXPECT_EQ(store_.Get()->spec().l1_mm, core::GeometrySpec().l1_mm);
  EXPECT_EQ(store_.Get()->spec().theta1_offset_rad, 0.0);
  EXPECT_EQ(GeometryAtStart().l1_mm, core::GeometrySpec().l1_mm);
  EXPECT_EQ(versions.List().size(), 5u);
  EXPECT_EQ(VersionFiles(), 4);
}

TEST_F(GeometryVersionsTest, AnUnknownVersionIsNotFoundAndChangesNothing) {
  GeometryVersions versions(dir_.string(), core::GeometrySpec(), &store_);
  ASSERT_TRUE(versions.Apply(Calibrated(0.4, 0.0), "job 1").ok());
  absl::StatusOr<GeometryVersion> r = versions.Rollback(7);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(r.status().message().find("version 7 is not known (versions 0..1)"),
            absl::string_view::npos)
      << r.status();
  EXPECT_EQ(versions.List().size(), 2u);
  EXPECT_EQ(versions.current(), 1);
  EXPECT_EQ(store_.Get()->spec().l1_mm, Calibrated(0.4, 0.0).l1_mm);
}

TEST_F(GeometryVersionsTest, AnInvalidGeometryNamesTheFieldAndChangesNothing) {
  GeometryVersions versions(dir_.string(), core::GeometrySpec(), &store_);
  core::GeometrySpec bad;
  bad.l2_mm = -1.0;
  absl::StatusOr<GeometryVersion> r = versions.Apply(bad, "typo");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("l2_mm"), absl::string_view::npos)
      << r.status();
  EXPECT_EQ(versions.List().size(), 1u);
  EXPECT_EQ(store_.Get()->spec().l2_mm, core::GeometrySpec().l2_mm);
  EXPECT_EQ(VersionFiles(), 0);
  EXPECT_FALSE(fs::exists(dir_ / kStateGeometryFile));
}

TEST_F(GeometryVersionsTest, AStateDirectoryThatCannotBeWrittenChangesNothing) {
  // The state directory's path is a regular file: nothing can be created
  // under it (root ignores permissions, so permissions would not do).
  const fs::path file = dir_ / "not-a-directory";
  std::ofstream(file) << "x";
  GeometryVersions versions(file.string(), core::GeometrySpec(), &store_);
  absl::StatusOr<GeometryVersion> r =
      versions.Apply(Calibrated(0.4, 0.0), "job 1");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInternal) << r.status();
  EXPECT_EQ(versions.List().size(), 1u);
  EXPECT_EQ(versions.current(), 0);
  EXPECT_EQ(store_.Get()->spec().l1_mm, core::GeometrySpec().l1_mm);
}

TEST_F(GeometryVersionsTest, AGeometryFileThatCannotBeReplacedLeavesNoVersion) {
  // The version file can be written, geometry.json cannot (a directory is
  // in its place): the apply fails as a whole, so a restart neither uses
  // the geometry nor lists it as a version.
  fs::create_directories(dir_ / kStateGeometryFile / "blocker");
  GeometryVersions versions(dir_.string(), core::GeometrySpec(), &store_);
  absl::StatusOr<GeometryVersion> r =
      versions.Apply(Calibrated(0.4, 0.0), "job 1");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInternal) << r.status();
  EXPECT_EQ(VersionFiles(), 0);
  EXPECT_EQ(store_.Get()->spec().l1_mm, core::GeometrySpec().l1_mm);
  GeometryVersions again(dir_.string(), core::GeometrySpec(), &store_);
  EXPECT_EQ(again.List().size(), 1u);
}

TEST_F(GeometryVersionsTest, AGeometryThatFailsTheSelfTestIsNotApplied) {
  // Assembles (RobotGeometry::Create accepts it) but on a small part of
  // the joint range only: short distal links close the loop only where
  // the elbows come near each other.
  core::GeometrySpec narrow;
  narrow.l2_mm = narrow.l3_mm = 45.0;
  ASSERT_TRUE(core::RobotGeometry::Create(narrow).ok());
  const absl::Status self_test =
      KinematicsSelfTest(core::RobotGeometry::Create(narrow).value());
  ASSERT_EQ(self_test.code(), absl::StatusCode::kFailedPrecondition)
      << self_test;
  EXPECT_NE(self_test.message().find("joint-grid poses assemble"),
            absl::string_view::npos)
      << self_test;
  GeometryVersions versions(dir_.string(), core::GeometrySpec(), &store_);
  absl::StatusOr<GeometryVersion> r = versions.Apply(narrow, "job 9");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(versions.List().size(), 1u);
  EXPECT_EQ(store_.Get()->spec().l2_mm, core::GeometrySpec().l2_mm);
  EXPECT_EQ(VersionFiles(), 0);
}

TEST(KinematicsSelfTestTest, PassesOnTheNominalAndACalibratedGeometry) {
  EXPECT_TRUE(KinematicsSelfTest(core::RobotGeometry::Default()).ok());
  EXPECT_TRUE(KinematicsSelfTest(
                  core::RobotGeometry::Create(Calibrated(1.3, 0.004)).value())
                  .ok());
}

}  // namespace
}  // namespace d2delta::runtime
