// Sample readers: CSV and JSON, every bad line reported with its number,
// nothing returned from a half-read file.

#include "d2delta/calibration/samples.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "d2delta/util/error_info.h"

namespace d2delta::calibration {
namespace {

TEST(SamplesCsvTest, ReadsRowsWithAndWithoutSigma) {
  const auto s = ParseSamplesCsv(
      "theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n"
      "0.1,-0.2,3.5,-130.25,0.02\n"
      "0.2,0.3,-4,-140,\n",
      "s.csv");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->size(), 2u);
  EXPECT_EQ((*s)[0].joints.theta1_rad, 0.1);
  EXPECT_EQ((*s)[0].joints.theta4_rad, -0.2);
  EXPECT_EQ((*s)[0].measured.x_mm, 3.5);
  EXPECT_EQ((*s)[0].measured.y_mm, -130.25);
  EXPECT_EQ((*s)[0].sigma_mm, 0.02);
  EXPECT_EQ((*s)[0].line, 2);
  EXPECT_EQ((*s)[1].sigma_mm, 0.0);  // default
  EXPECT_EQ((*s)[1].line, 3);
}

TEST(SamplesCsvTest, ColumnsByNameCommentsBlankLinesCrlfAndBom) {
  const auto s = ParseSamplesCsv(
      "\xEF\xBB\xBF# measured 2024-05-01\r\n"
      " x_mm , y_mm, theta4_rad ,theta1_rad\r\n"
      "\r\n"
      "1,2,3,4\r\n"
      "  # a comment\r\n"
      "5,6,7,8",
      "s.csv");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->size(), 2u);
  EXPECT_EQ((*s)[0].measured.x_mm, 1);
  EXPECT_EQ((*s)[0].measured.y_mm, 2);
  EXPECT_EQ((*s)[0].joints.theta4_rad, 3);
  EXPECT_EQ((*s)[0].joints.theta1_rad, 4);
  EXPECT_EQ((*s)[0].line, 4);
  EXPECT_EQ((*s)[1].line, 6);
}

TEST(SamplesCsvTest, EveryBadLineIsListedAndNothingIsRead) {
  const auto s = ParseSamplesCsv(
      "theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n"
      "0.1,0.2,1,2,\n"       // 2 ok
      "0.1,abc,1,2,\n"       // 3 not a number
      "0.1,0.2,1\n"          // 4 field count
      "0.1,0.2,nan,2,\n"     // 5 not finite
      "0.1,0.2,1,2,-0.1\n"   // 6 negative sigma
      "0.1,0.2,,,\n"         // 7 not measured
      "0.1,0.2,1,2,0\n"      // 8 zero sigma
      "0.1,0.2,1,2,0.05\n",  // 9 ok
      "bad.csv");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string m(s.status().message());
  EXPECT_NE(m.find("bad.csv: 6 bad lines, nothing read"), std::string::npos)
      << m;
  EXPECT_NE(m.find("line 3: theta4_rad = 'abc' is not a number"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("line 4: expected 5 fields, found 3"), std::string::npos)
      << m;
  EXPECT_NE(m.find("line 5: x_mm = nan is not finite"), std::string::npos) << m;
  EXPECT_NE(m.find("line 6: sigma_mm = -0.1 must be finite and > 0"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("line 7: x_mm and y_mm are empty (pose not measured yet?)"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("line 8: sigma_mm = 0"), std::string::npos) << m;
  EXPECT_EQ(m.find("line 2:"), std::string::npos);
  EXPECT_EQ(m.find("line 9:"), std::string::npos);
  EXPECT_EQ(util::ErrorField(s.status()), "samples");
}

TEST(SamplesCsvTest, ListIsCappedButCountIsComplete) {
  std::string text = "theta1_rad,theta4_rad,x_mm,y_mm\n";
  for (int i = 0; i < 30; ++i) text += "x,0,0,0\n";
  SampleReadOptions o;
  o.max_listed_errors = 5;
  const auto s = ParseSamplesCsv(text, "many.csv", o);
  ASSERT_FALSE(s.ok());
  const std::string m(s.status().message());
  EXPECT_NE(m.find("30 bad lines"), std::string::npos) << m;
  EXPECT_NE(m.find("line 6:"), std::string::npos);
  EXPECT_EQ(m.find("line 7:"), std::string::npos);
  EXPECT_NE(m.find("... and 25 more bad lines"), std::string::npos) << m;
}

TEST(SamplesCsvTest, HeaderErrors) {
  struct {
    const char* text;
    const char* expected;
  } cases[] = {
      {"", "no header row"},
      {"# only a comment\n", "no header row"},
      {"theta1_rad,theta4_rad,x_mm,y_mm\n", "no samples after the header"},
      {"theta1_rad,theta4_rad,x_mm\n1,2,3\n",
       "line 1: the header lacks column 'y_mm'"},
      {"theta1_rad,theta4_rad,x_mm,y_mm,z_mm\n",
       "line 1: unknown column 'z_mm'"},
      {"theta1_rad,theta1_rad,x_mm,y_mm\n",
       "line 1: column 'theta1_rad' appears twice"},
  };
  for (const auto& c : cases) {
    const auto s = ParseSamplesCsv(c.text, "h.csv");
    ASSERT_FALSE(s.ok()) << c.text;
    EXPECT_NE(std::string(s.status().message()).find(c.expected),
              std::string::npos)
        << s.status();
  }
}

TEST(SamplesCsvTest, UnmeasuredPosesOnlyWhenAllowed) {
  const char* text = "theta1_rad,theta4_rad,x_mm,y_mm\n0.1,0.2,,\n";
  EXPECT_FALSE(ParseSamplesCsv(text, "p.csv").ok());
  SampleReadOptions o;
  o.allow_unmeasured = true;
  const auto s = ParseSamplesCsv(text, "p.csv", o);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE((*s)[0].measured_valid);
  // Half a position is still an error.
  EXPECT_FALSE(ParseSamplesCsv("theta1_rad,theta4_rad,x_mm,y_mm\n0.1,0.2,1,\n",
                               "p.csv", o)
                   .ok());
}

TEST(SamplesCsvTest, WriterRoundTrips) {
  std::vector<Sample> in(2);
  in[0].joints = {0.1234567890123, -0.5};
  in[0].measured = {1.0 / 3.0, -123.456789012345};
  in[0].sigma_mm = 0.04;
  in[1].joints = {0.2, 0.3};
  in[1].measured_valid = false;
  SampleReadOptions o;
  o.allow_unmeasured = true;
  const auto out = ParseSamplesCsv(SamplesToCsv(in), "rt.csv", o).value();
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].joints.theta1_rad, in[0].joints.theta1_rad);
  EXPECT_EQ(out[0].measured.x_mm, in[0].measured.x_mm);
  EXPECT_EQ(out[0].measured.y_mm, in[0].measured.y_mm);
  EXPECT_EQ(out[0].sigma_mm, 0.04);
  EXPECT_FALSE(out[1].measured_valid);
  EXPECT_EQ(out[1].sigma_mm, 0.0);
}

TEST(SamplesJsonTest, ReadsArrayOrObject) {
  const char* array =
      "[\n"
      "  {\"theta1_rad\": 0.1, \"theta4_rad\": -0.2, \"x_mm\": 3.5,\n"
      "   \"y_mm\": -130.25, \"sigma_mm\": 0.02},\n"
      "  {\"theta1_rad\": 0.2, \"theta4_rad\": 0.3, \"x_mm\": -4, "
      "\"y_mm\": -140}\n"
      "]\n";
  const auto a = ParseSamplesJson(array, "a.json");
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_EQ(a->size(), 2u);
  EXPECT_EQ((*a)[0].measured.y_mm, -130.25);
  EXPECT_EQ((*a)[0].sigma_mm, 0.02);
  EXPECT_EQ((*a)[0].line, 2);
  EXPECT_EQ((*a)[1].line, 4);
  EXPECT_EQ((*a)[1].sigma_mm, 0.0);
  const auto o =
      ParseSamplesJson(std::string("{\"samples\": ") + array + "}", "o.json");
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->size(), 2u);
}

TEST(SamplesJsonTest, BadEntriesWithLineNumbers) {
  const char* text =
      "{\"samples\": [\n"
      "  {\"theta1_rad\": 0.1, \"theta4_rad\": 0.2, \"x_mm\": 1, \"y_mm\": "
      "2},\n"
      "  {\"theta1_rad\": \"abc\", \"theta4_rad\": 0.2, \"x_mm\": 1, "
      "\"y_mm\": 2},\n"
      "  {\"theta1_rad\": 0.1, \"x_mm\": 1, \"y_mm\": 2},\n"
      "  {\"theta1_rad\": 0.1, \"theta4_rad\": 0.2, \"x_mm\": 1, \"y_mm\": 2, "
      "\"z\": 1},\n"
      "  {\"theta1_rad\": 0.1, \"theta4_rad\": 0.2, \"x_mm\": 1, \"y_mm\": 2, "
      "\"sigma_mm\": -1},\n"
      "  7\n"
      "]}\n";
  const auto s = ParseSamplesJson(text, "bad.json");
  ASSERT_FALSE(s.ok());
  const std::string m(s.status().message());
  EXPECT_NE(m.find("bad.json: 5 bad lines, nothing read"), std::string::npos)
      << m;
  EXPECT_NE(m.find("line 3: sample 1: theta1_rad = 'abc' is not a number"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("line 4: sample 2: theta4_rad is missing"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("line 5: sample 3: unknown key 'z'"), std::string::npos)
      << m;
  EXPECT_NE(m.find("line 6: sample 4: sigma_mm = -1 must be finite and > 0"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("line 7: sample 5: not an object"), std::string::npos) << m;
}

TEST(SamplesJsonTest, SyntaxAndShapeErrors) {
  const auto syntax = ParseSamplesJson("[{\"theta1_rad\": 1,,]", "x.json");
  ASSERT_FALSE(syntax.ok());
  EXPECT_NE(std::string(syntax.status().message()).find("x.json:1:"),
            std::string::npos)
      << syntax.status();
  EXPECT_FALSE(ParseSamplesJson("{\"poses\": []}", "x.json").ok());
  EXPECT_FALSE(ParseSamplesJson("42", "x.json").ok());
  EXPECT_FALSE(ParseSamplesJson("[]", "x.json").ok());
}

// The reader is a JSON parser, not a YAML one: what YAML would also read
// (unquoted keys, comments, single quotes, trailing commas, special floats)
// is a syntax error with its line and column, a key given twice is refused,
// and a quoted number is a string.
TEST(SamplesJsonTest, StrictJsonOnly) {
  const std::string sample = "\"theta4_rad\": 0.2, \"x_mm\": 1, \"y_mm\": 2}";
  struct Case {
    std::string text;
    const char* expected;
  } cases[] = {
      {"[{theta1_rad: 0.1, " + sample + "]", "x.json:1:3: "},
      {"[\n# a comment\n{\"theta1_rad\": 0.1, " + sample + "]", "x.json:2:1: "},
      {"[{'theta1_rad': 0.1, " + sample + "]", "x.json:1:3: "},
      {"[{\"theta1_rad\": 0.1, " + sample + ",]", "x.json:1:"},
      {"[{\"theta1_rad\": NaN, " + sample + "]", "x.json:1:17: "},
      {"[{\"theta1_rad\": .inf, " + sample + "]", "x.json:1:17: "},
      {"[{\"theta1_rad\": 0.1,\n  \"theta1_rad\": 0.2, " + sample + "]",
       "x.json:2:3: Duplicate key: 'theta1_rad'"},
  };
  for (const Case& c : cases) {
    const auto s = ParseSamplesJson(c.text, "x.json");
    ASSERT_FALSE(s.ok()) << c.text;
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(s.status().message()).find(c.expected),
              std::string::npos)
        << c.text << "\n -> " << s.status();
  }
  const auto quoted =
      ParseSamplesJson("[{\"theta1_rad\": \"0.1\", " + sample + "]", "q.json");
  ASSERT_FALSE(quoted.ok());
  EXPECT_NE(std::string(quoted.status().message())
                .find("line 1: sample 0: theta1_rad = '0.1' is not a number"),
            std::string::npos)
      << quoted.status();
  // A number beyond double range is refused, on its line: jsoncpp 1.9.5
  // (Debian 12) calls it no number, later versions read infinity, which the
  // sample check refuses.
  const auto huge = ParseSamplesJson(
      "[{\"theta1_rad\": 0.1, \"theta4_rad\": 0.2, \"x_mm\": 1e400, "
      "\"y_mm\": 2}]",
      "h.json");
  ASSERT_FALSE(huge.ok());
  const std::string huge_message(huge.status().message());
  EXPECT_TRUE(huge_message.find("h.json:1:49: '1e400' is not a number") !=
                  std::string::npos ||
              huge_message.find("line 1: sample 0: x_mm = inf is not finite") !=
                  std::string::npos)
      << huge.status();
  // A BOM is skipped and lines still count from the file's first.
  const auto bom = ParseSamplesJson(
      "\xEF\xBB\xBF[\n{\"theta1_rad\": 0.1, \"theta4_rad\": 0.2},\n"
      "{\"theta1_rad\": \"x\", \"theta4_rad\": 0.2}]",
      "b.json", SampleReadOptions{true, 20});
  ASSERT_FALSE(bom.ok());
  EXPECT_NE(std::string(bom.status().message())
                .find("line 3: sample 1: theta1_rad = 'x' is not a number"),
            std::string::npos)
      << bom.status();
  // Nesting beyond the parser's limit is an error, not a crash.
  const auto deep = ParseSamplesJson(std::string(5000, '['), "d.json");
  ASSERT_FALSE(deep.ok());
  EXPECT_EQ(deep.status().code(), absl::StatusCode::kInvalidArgument);
  // Valid JSON in any layout: tabs, no spaces, CRLF, exponents, null as
  // left out (sigma_mm), unmeasured poses when allowed.
  const auto tight = ParseSamplesJson(
      "[\r\n\t{\"theta1_rad\":1E-1,\"theta4_rad\":-2e-1,\"x_mm\":3.5,"
      "\"y_mm\":-130.25,\"sigma_mm\":null},\r\n\t{\"theta1_rad\":0,"
      "\"theta4_rad\":0}\r\n]",
      "t.json", SampleReadOptions{true, 20});
  ASSERT_TRUE(tight.ok()) << tight.status();
  ASSERT_EQ(tight->size(), 2u);
  EXPECT_EQ((*tight)[0].joints.theta1_rad, 0.1);
  EXPECT_EQ((*tight)[0].joints.theta4_rad, -0.2);
  EXPECT_EQ((*tight)[0].sigma_mm, 0.0);
  EXPECT_EQ((*tight)[0].line, 2);
  EXPECT_EQ((*tight)[1].line, 3);
  EXPECT_FALSE((*tight)[1].measured_valid);
}

TEST(SamplesFileTest, ChoosesTheReaderByExtensionAndReportsMissingFiles) {
  const std::string dir = ::testing::TempDir();
  const std::string csv = dir + "/calib_samples_test.csv";
  const std::string json = dir + "/calib_samples_test.JSON";
  std::ofstream(csv) << "theta1_rad,theta4_rad,x_mm,y_mm\n0,0,0,-132\n";
  std::ofstream(json) << "[{\"theta1_rad\": 0, \"theta4_rad\": 0, \"x_mm\": 0, "
                         "\"y_mm\": -132}]";
  EXPECT_EQ(ReadSamplesFile(csv).value().size(), 1u);
  EXPECT_EQ(ReadSamplesFile(json).value().size(), 1u);
  const auto missing = ReadSamplesFile(dir + "/no_such_file.csv");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  std::remove(csv.c_str());
  std::remove(json.c_str());
}

}  // namespace
}  // namespace d2delta::calibration
