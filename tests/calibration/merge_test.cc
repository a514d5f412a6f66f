// d2calib merge: a capture (joint angles per pose index and time) joined
// with a measuring device's export (positions), by index and by time; every
// gap, duplicate and tolerance problem named with file, line and rule, and
// nothing merged then; the result read back by the samples reader.

#include "d2delta/calibration/merge.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/kinematics.h"

namespace d2delta::calibration {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr char kCapture[] =
    "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n"
    "1,2026-03-01T10:15:02.250Z,0.1,-0.2,,,\n"
    "2,2026-03-01T10:15:04.500Z,0.2,0.3,,,\n"
    "3,2026-03-01T10:15:06.750Z,-0.4,0.5,,,\n";

// 2026-03-01T10:15:02Z in unix seconds (Python's datetime).
constexpr double kUnix = 1772360102.0;

std::string MessageOf(const absl::Status& s) {
  return std::string(s.message());
}

// The problem text of a failed merge, or "" (and a test failure) when it
// succeeded.
std::string Problems(absl::string_view capture, absl::string_view device,
                     const MergeOptions& options = {}) {
  absl::StatusOr<std::vector<Sample>> r =
      MergeCaptureCsv(capture, "capture.csv", device, "device.csv", options);
  EXPECT_FALSE(r.ok()) << "merged " << (r.ok() ? r->size() : 0) << " samples";
  if (r.ok()) return "";
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  return MessageOf(r.status());
}

TEST(MergeTest, JoinsByIndexInCaptureOrderWithMappedColumns) {
  // A device export: its own column names, quotes, extra columns, rows in
  // another order, a comment, CRLF.
  const std::string device =
      "# Tracker export\r\n"
      "\"Point\",\"Temp\",\"X\",\"Y\",\"U\"\r\n"
      "3,20.1,-6.5,-140.25,\r\n"
      "1,20.0,4.5,-130.125,0.02\r\n"
      "2,20.0,-1,-135,0.5\r\n";
  MergeOptions options;
  ASSERT_TRUE(
      ParseDeviceColumns("index=Point, x=X, y=Y, sigma=U", &options.device)
          .ok());
  const auto s =
      MergeCaptureCsv(kCapture, "capture.csv", device, "device.csv", options);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->size(), 3u);
  EXPECT_EQ((*s)[0].joints.theta1_rad, 0.1);
  EXPECT_EQ((*s)[0].joints.theta4_rad, -0.2);
  EXPECT_EQ((*s)[0].measured.x_mm, 4.5);
  EXPECT_EQ((*s)[0].measured.y_mm, -130.125);
  EXPECT_EQ((*s)[0].sigma_mm, 0.02);
  EXPECT_EQ((*s)[1].joints.theta1_rad, 0.2);
  EXPECT_EQ((*s)[1].measured.x_mm, -1);
  EXPECT_EQ((*s)[1].sigma_mm, 0.5);
  EXPECT_EQ((*s)[2].joints.theta4_rad, 0.5);
  EXPECT_EQ((*s)[2].measured.y_mm, -140.25);
  EXPECT_EQ((*s)[2].sigma_mm, 0.0);  // empty: the default
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE((*s)[i].measured_valid);
    EXPECT_EQ((*s)[i].line, i + 2);  // SamplesToCsv's lines
  }
}

TEST(MergeTest, JoinsByTimeWithinTheToleranceInEveryTimeForm) {
  // Device times 10 ms early, 20 ms late (another offset, a space for T)
  // and in unix seconds 30 ms late; 40 ms from the capture's at most.
  const std::string device = absl::StrFormat(
      "time,x_mm,y_mm\n"
      "2026-03-01T10:15:02.240Z,1,-131\n"
      "2026-03-01 11:15:04.520+01:00,2,-132\n"
      "%.3f,3,-133\n",
      kUnix + 4.78);
  MergeOptions options;
  options.key = MergeKey::kTime;
  const auto s =
      MergeCaptureCsv(kCapture, "capture.csv", device, "device.csv", options);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->size(), 3u);
  EXPECT_EQ((*s)[0].measured.x_mm, 1);
  EXPECT_EQ((*s)[1].measured.x_mm, 2);
  EXPECT_EQ((*s)[2].measured.x_mm, 3);
  EXPECT_EQ((*s)[2].joints.theta1_rad, -0.4);

  options.time_tolerance = absl::Milliseconds(25);  // the third is 30 ms off
  const std::string m = Problems(kCapture, device, options);
  EXPECT_THAT(m, HasSubstr("merge: 2 problems, nothing merged"));
  EXPECT_THAT(m, HasSubstr("capture.csv:4: [beyond-tolerance] index 3 at "
                           "2026-03-01T10:15:06.750Z: no row of device.csv "
                           "within 25 ms (nearest: line 4, +30.0 ms)"));
  EXPECT_THAT(m, HasSubstr("device.csv:4: [no-capture-row]"));
}

TEST(MergeTest, ContinuousDeviceLogNeedsAllowExtraRows) {
  // A device logging every 100 ms from 10:15:02.030 to 10:15:07.030: one
  // reading within 40 ms of each capture time (02.230, 04.530, 06.730), the
  // other 48 unclaimed.
  std::string device = "time,x_mm,y_mm\n";
  for (int i = 0; i <= 50; ++i) {
    absl::StrAppendFormat(&device, "%.3f,%d,-150\n", kUnix + 0.03 + 0.1 * i, i);
  }
  MergeOptions options;
  options.key = MergeKey::kTime;
  options.time_tolerance = absl::Milliseconds(40);
  const std::string m = Problems(kCapture, device, options);
  EXPECT_THAT(m, HasSubstr("merge: 48 problems, nothing merged"));
  EXPECT_THAT(m, HasSubstr("device.csv:2: [no-capture-row] "
                           "2026-03-01T10:15:02.030Z: no row of capture.csv "
                           "within 40 ms"));
  EXPECT_THAT(m, Not(HasSubstr("device.csv:4:")));        // claimed
  EXPECT_THAT(m, HasSubstr("... and 28 more problems"));  // 20 listed
  options.allow_extra_device_rows = true;
  const auto s =
      MergeCaptureCsv(kCapture, "capture.csv", device, "device.csv", options);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->size(), 3u);
  EXPECT_EQ((*s)[0].measured.x_mm, 2);
  EXPECT_EQ((*s)[1].measured.x_mm, 25);
  EXPECT_EQ((*s)[2].measured.x_mm, 47);

  // At 50 ms, 02.230 and 02.280 are both candidates for 02.250.
  options.time_tolerance = absl::Milliseconds(50);
  device = absl::StrFormat("time,x_mm,y_mm\n%.3f,1,-150\n%.3f,2,-150\n",
                           kUnix + 0.23, kUnix + 0.28);
  const std::string a = Problems(kCapture, device, options);
  EXPECT_THAT(a, HasSubstr("capture.csv:2: [ambiguous-time] index 1 at "
                           "2026-03-01T10:15:02.250Z: 2 rows of device.csv "
                           "within 50 ms: line 2 (-20.0 ms), line 3 (+30.0 "
                           "ms)"));
}

TEST(MergeTest, OneDeviceRowClaimedByTwoCaptureRowsIsAmbiguous) {
  const std::string capture =
      "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n"
      "1,2026-03-01T10:15:02.250Z,0.1,-0.2,,,\n"
      "2,2026-03-01T10:15:02.270Z,0.2,0.3,,,\n";
  const std::string device = absl::StrFormat(
      "time,x_mm,y_mm\n%.3f,1,-150\n%.3f,2,-150\n", kUnix + 0.26, kUnix + 9);
  MergeOptions options;
  options.key = MergeKey::kTime;
  const std::string m = Problems(capture, device, options);
  EXPECT_THAT(m, HasSubstr("device.csv:2: [ambiguous-time] "
                           "2026-03-01T10:15:02.260Z is within 50 ms of lines "
                           "2, 3 of capture.csv"));
  EXPECT_THAT(m, HasSubstr("device.csv:3: [no-capture-row]"));
}

TEST(MergeTest, CaptureGapsDuplicatesAndBadRowsAreListedWithTheirLines) {
  const std::string capture =
      "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n"
      "1,2026-03-01T10:15:02.250Z,0.1,-0.2,,,\n"  // 2
      "2,,0.2,0.3,,,\n"                           // 3 ok by index
      "2,2026-03-01T10:15:04.000Z,0.2,0.3,,,\n"   // 4 duplicate
      "5,2026-03-01T10:15:05.000Z,0.2,0.3,,,\n";  // 5 gap 3-4
  const std::string device =
      "index,x_mm,y_mm\n1,1,-150\n2,2,-150\n3,3,-150\n4,4,-150\n5,5,-150\n";
  const std::string m = Problems(capture, device);
  EXPECT_THAT(m, HasSubstr("capture.csv:4: [duplicate-index] index 2 again "
                           "(first at line 3)"));
  EXPECT_THAT(m, HasSubstr("capture.csv:5: [missing-index] indices 3-4 "
                           "missing (2 at line 3, 5 at line 5)"));
  EXPECT_THAT(m, HasSubstr("device.csv:4: [no-capture-row] index 3: no row "
                           "of capture.csv has it"));
  EXPECT_THAT(m, HasSubstr("device.csv:5: [no-capture-row] index 4"));
  EXPECT_THAT(m, HasSubstr("merge: 4 problems"));

  // Row-level problems: each named; the join is not attempted then (it
  // would only report the bad rows again as gaps).
  const std::string bad =
      "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n"
      "0,,0.1,-0.2,,,\n"          // 2 index not positive
      "2,yesterday,0.2,0.3,,,\n"  // 3 time
      "3,,abc,0.3,,,\n"           // 4 number
      "4,,0.2,inf,,,\n"           // 5 not finite
      "5,,0.2,0.3,12.5,,\n"       // 6 filled
      "6,,0.2,0.3,,\n"            // 7 field count
      "7,,,0.3,,,\n";             // 8 empty
  const std::string b = Problems(bad, device);
  EXPECT_THAT(b, HasSubstr("merge: 7 problems"));
  EXPECT_THAT(b, HasSubstr("capture.csv:2: [index] index = '0' is not a "
                           "positive integer"));
  EXPECT_THAT(b, HasSubstr("capture.csv:3: [time] time: 'yesterday' is not a "
                           "time"));
  EXPECT_THAT(b, HasSubstr("capture.csv:4: [number] theta1_rad = 'abc' is "
                           "not a number"));
  EXPECT_THAT(b, HasSubstr("capture.csv:5: [not-finite] theta4_rad = 'inf' "
                           "is not finite"));
  EXPECT_THAT(b, HasSubstr("capture.csv:6: [filled] x_mm = '12.5'"));
  EXPECT_THAT(b, HasSubstr("capture.csv:7: [field-count] expected 7 fields "
                           "(as the header), found 6"));
  EXPECT_THAT(b, HasSubstr("capture.csv:8: [empty] theta1_rad is empty"));
  EXPECT_THAT(b, Not(HasSubstr("no-capture-row")));
}

TEST(MergeTest, DeviceGapsDuplicatesAndBadNumbersAreListedWithTheirLines) {
  const std::string device =
      "index,x_mm,y_mm,sigma_mm\n"
      "1,1,-150,\n"    // 2
      "1,1.5,-150,\n"  // 3 duplicate
      "9,3,-150,\n";   // 4 not in the capture; 2 and 3 missing
  const std::string m = Problems(kCapture, device);
  EXPECT_THAT(m, HasSubstr("merge: 4 problems"));
  EXPECT_THAT(m, HasSubstr("device.csv:3: [duplicate-index] index 1 again "
                           "(first at line 2)"));
  EXPECT_THAT(m, HasSubstr("capture.csv:3: [no-device-row] index 2: no row "
                           "of device.csv has it"));
  EXPECT_THAT(m, HasSubstr("capture.csv:4: [no-device-row] index 3"));
  EXPECT_THAT(m, HasSubstr("device.csv:4: [no-capture-row] index 9"));

  const std::string bad =
      "index,x_mm,y_mm,sigma_mm\n"
      "1,nan,-150,\n"     // 2 not finite
      "2,1,,\n"           // 3 empty (no reading)
      "3,1,-150,-0.1\n";  // 4 sigma
  const std::string b = Problems(kCapture, bad);
  EXPECT_THAT(b, HasSubstr("merge: 3 problems"));
  EXPECT_THAT(b, HasSubstr("device.csv:2: [not-finite] x_mm = 'nan' is not "
                           "finite"));
  EXPECT_THAT(b, HasSubstr("device.csv:3: [empty] y_mm is empty"));
  EXPECT_THAT(b, HasSubstr("device.csv:4: [sigma] sigma_mm = '-0.1' must be "
                           "a finite number > 0"));
}

TEST(MergeTest, HeadersNameWhatIsMissing) {
  const std::string m =
      Problems("index,when,theta1_rad,x_mm,y_mm\n1,,0.1,,\n", "X,Y\n1,2\n");
  EXPECT_THAT(m, HasSubstr("capture.csv:1: [header] unknown column 'when'"));
  EXPECT_THAT(m, HasSubstr("capture.csv:1: [header] the header lacks column "
                           "'theta4_rad'"));
  EXPECT_THAT(m, HasSubstr("device.csv:1: [header] no column 'index' for "
                           "index (columns: X,Y)"));
  EXPECT_THAT(m, HasSubstr("device.csv:1: [header] no column 'x_mm' for x"));

  MergeOptions by_time;
  by_time.key = MergeKey::kTime;
  const std::string t = Problems("index,theta1_rad,theta4_rad\n1,0.1,0.2\n",
                                 "time,x_mm,x_mm,y_mm\n1,2,3,4\n", by_time);
  EXPECT_THAT(t, HasSubstr("capture.csv:1: [header] the header lacks column "
                           "'time' (needed to join by time)"));
  EXPECT_THAT(t, HasSubstr("device.csv:1: [header] column 'x_mm' (x) appears "
                           "2 times"));
  EXPECT_THAT(Problems("", "index,x_mm,y_mm\n"),
              HasSubstr("capture.csv: [header] no header row"));
  EXPECT_THAT(Problems(kCapture, "index,x_mm,y_mm\n# nothing\n"),
              HasSubstr("device.csv: [empty] no rows after the header"));
}

TEST(MergeTest, DeviceColumnSpecAndTimestamps) {
  DeviceColumns c;
  ASSERT_TRUE(ParseDeviceColumns("x=X , y=Y", &c).ok());
  EXPECT_EQ(c.x, "X");
  EXPECT_EQ(c.y, "Y");
  EXPECT_EQ(c.index, "index");
  EXPECT_EQ(c.sigma, "sigma_mm");
  ASSERT_TRUE(ParseDeviceColumns("", &c).ok());
  EXPECT_EQ(c.x, "X");
  for (const char* bad : {"x", "x=", "z=Z", "x=A,x=B", "=A"}) {
    DeviceColumns d;
    const absl::Status s = ParseDeviceColumns(bad, &d);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_EQ(d.x, "x_mm") << bad;  // unchanged
  }

  const absl::Time t =
      absl::FromUnixSeconds(1772360102) + absl::Milliseconds(250);
  for (const char* text :
       {"2026-03-01T10:15:02.250Z", "2026-03-01t10:15:02.25z",
        "2026-03-01 10:15:02.250Z", "2026-03-01T12:15:02.250+02:00",
        "1772360102.25", " 1772360102.250 "}) {
    const auto parsed = ParseTimestamp(text);
    ASSERT_TRUE(parsed.ok()) << text << ": " << parsed.status();
    EXPECT_LT(absl::AbsDuration(*parsed - t), absl::Microseconds(1)) << text;
  }
  for (const char* text : {"2026-03-01T10:15:02.250", "10:15:02", "", "nan",
                           "inf", "2026-02-30T10:15:02Z"}) {
    EXPECT_EQ(ParseTimestamp(text).status().code(),
              absl::StatusCode::kInvalidArgument)
        << text;
  }
}

TEST(MergeTest, MergedSamplesRoundTripThroughTheSamplesReader) {
  // Capture angles off the poses by a few encoder counts, positions from
  // core FK of the nominal geometry at those angles (the truth the fit would
  // see), a sigma on one row.
  const core::RobotGeometry g = core::RobotGeometry::Default();
  const double q[][2] = {{0.0, 0.0},
                         {M_PI / 4, M_PI / 4},
                         {0.2, -0.1},
                         {-0.367604772570, 0.202245426175}};
  std::string capture = "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n";
  std::string device = "Nr;dummy,X,Y,sigma_mm\n";  // ';' is just a name here
  for (int i = 0; i < 4; ++i) {
    const double t1 = q[i][0] + 1.3e-5 * i, t4 = q[i][1] - 2.1e-5 * i;
    absl::StrAppendFormat(&capture, "%d,%.3f,%.17g,%.17g,,,\n", i + 1,
                          kUnix + i, t1, t4);
    const core::Configuration c = core::ForwardKinematics(g, {t1, t4}).value();
    absl::StrAppendFormat(&device, "%d,%.17g,%.17g,%s\n", i + 1, c.tool.x_mm,
                          c.tool.y_mm, i == 2 ? "0.07" : "");
  }
  MergeOptions options;
  ASSERT_TRUE(
      ParseDeviceColumns("index=Nr;dummy,x=X,y=Y", &options.device).ok());
  const auto merged =
      MergeCaptureCsv(capture, "capture.csv", device, "device.csv", options);
  ASSERT_TRUE(merged.ok()) << merged.status();
  const std::string csv = SamplesToCsv(*merged);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm");
  const auto read = ParseSamplesCsv(csv, "samples.csv");
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_EQ(read->size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const Sample& s = (*read)[i];
    const double t1 = q[i][0] + 1.3e-5 * i, t4 = q[i][1] - 2.1e-5 * i;
    EXPECT_EQ(s.joints.theta1_rad, t1);  // 17 digits: exact
    EXPECT_EQ(s.joints.theta4_rad, t4);
    const core::Configuration c = core::ForwardKinematics(g, {t1, t4}).value();
    EXPECT_EQ(s.measured.x_mm, c.tool.x_mm);
    EXPECT_EQ(s.measured.y_mm, c.tool.y_mm);
    EXPECT_EQ(s.sigma_mm, i == 2 ? 0.07 : 0.0);
    EXPECT_EQ(s.line, (*merged)[i].line);
  }
  // The first pose is the paper-notes reference (0, 0) -> (0, -132.7648).
  EXPECT_NEAR((*read)[0].measured.y_mm, -132.764792950, 1e-9);
}

TEST(MergeTest, FilesAreReadAndAMissingOneIsNotFound) {
  const auto r =
      MergeCaptureFiles("/nonexistent/capture.csv", "/nonexistent/device.csv");
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(MessageOf(r.status()), HasSubstr("/nonexistent/capture.csv"));
}

}  // namespace
}  // namespace d2delta::calibration
