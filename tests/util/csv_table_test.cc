// The shared CSV layer: lines split into header and rows with their
// numbers (BOM, CRLF, blank lines and comments), and the one error that
// lists bad lines, capped but with the complete count.

#include "d2delta/util/csv_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "d2delta/util/error_info.h"

namespace d2delta::util {
namespace {

using ::testing::ElementsAre;
using ::testing::EndsWith;
using ::testing::HasSubstr;
using ::testing::Not;

TEST(SplitCsvTest, SkipsBomCrlfBlankLinesAndCommentsKeepingLineNumbers) {
  const util::CsvTable t = util::SplitCsv(
      "\xEF\xBB\xBF# a comment\r\n"  // 1
      "  a , b,c  \r\n"              // 2 header
      "\r\n"                         // 3 blank
      "   \t\n"                      // 4 whitespace only
      "1,,3\r\n"                     // 5
      "  # indented comment\n"       // 6
      "4, 5 ,6,7\n"                  // 7 (field count as found)
      "8\n");                        // 8; the empty "line 9" is skipped
  EXPECT_EQ(t.header_line, 2);
  EXPECT_THAT(t.header, ElementsAre("a", "b", "c"));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0].line, 5);
  EXPECT_THAT(t.rows[0].fields, ElementsAre("1", "", "3"));
  EXPECT_EQ(t.rows[1].line, 7);
  EXPECT_THAT(t.rows[1].fields, ElementsAre("4", "5", "6", "7"));
  EXPECT_EQ(t.rows[2].line, 8);
  EXPECT_THAT(t.rows[2].fields, ElementsAre("8"));
}

TEST(SplitCsvTest, NoHeaderInAnEmptyOrCommentOnlyText) {
  for (const char* text : {"", "\n\n", "\xEF\xBB\xBF", "# only\r\n  \n"}) {
    const util::CsvTable t = util::SplitCsv(text);
    EXPECT_EQ(t.header_line, 0) << text;
    EXPECT_TRUE(t.header.empty()) << text;
    EXPECT_TRUE(t.rows.empty()) << text;
  }
}

TEST(SplitCsvTest, QuotesStayUnlessUnquoting) {
  const std::string text = "\"a\", \" b \"\n\"1\",\"\n";
  const util::CsvTable kept = util::SplitCsv(text);
  EXPECT_THAT(kept.header, ElementsAre("\"a\"", "\" b \""));
  util::CsvSplitOptions options;
  options.unquote = true;
  const util::CsvTable unquoted = util::SplitCsv(text, options);
  EXPECT_THAT(unquoted.header, ElementsAre("a", "b"));
  ASSERT_EQ(unquoted.rows.size(), 1u);
  EXPECT_THAT(unquoted.rows[0].fields, ElementsAre("1", "\""));  // lone quote
}

TEST(LineErrorsTest, ListsEveryLineAndCountsLinesNotMessages) {
  util::LineErrors errors("poses.csv");
  EXPECT_TRUE(errors.empty());
  errors.Add(3, "theta4_rad = 'zz' is not a number");
  errors.Add(3, "theta1_rad is empty");  // the same line: still one
  errors.Add(5, "expected 2 fields, found 1");
  EXPECT_FALSE(errors.empty());
  EXPECT_EQ(errors.count(), 2);
  const absl::Status s = errors.ToStatus();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "poses.csv: 2 bad lines, nothing read:\n"
            "  line 3: theta4_rad = 'zz' is not a number\n"
            "  line 3: theta1_rad is empty\n"
            "  line 5: expected 2 fields, found 1");
  EXPECT_EQ(util::ErrorField(s), "");
}

TEST(LineErrorsTest, OneBadLineIsSingular) {
  util::LineErrors errors("s.csv");
  errors.Add(2, "x_mm is empty");
  EXPECT_EQ(errors.ToStatus().message(),
            "s.csv: 1 bad line, nothing read:\n  line 2: x_mm is empty");
}

TEST(LineErrorsTest, ListIsCappedButCountIsComplete) {
  util::LineErrorsOptions options;
  options.max_listed = 3;
  util::LineErrors errors("many.csv", options);
  for (int line = 2; line <= 31; ++line) errors.Add(line, "bad");
  EXPECT_EQ(errors.count(), 30);
  const std::string m(errors.ToStatus().message());
  EXPECT_THAT(m, HasSubstr("many.csv: 30 bad lines, nothing read:\n"));
  EXPECT_THAT(m, HasSubstr("\n  line 4: bad\n"));
  EXPECT_THAT(m, Not(HasSubstr("line 5:")));
  EXPECT_THAT(m, EndsWith("\n  ... and 27 more bad lines"));

  util::LineErrors one_more("x.csv", options);
  for (int line = 1; line <= 4; ++line) one_more.Add(line, "bad");
  EXPECT_THAT(std::string(one_more.ToStatus().message()),
              EndsWith("\n  ... and 1 more bad line"));
}

TEST(LineErrorsTest, EntriesAndUnknownLinesCountEach) {
  util::LineErrors errors("s.json");
  errors.Add(0, "sample 2 (line unknown): not an object");
  errors.Add(0, "sample 3 (line unknown): not an object");
  errors.AddEntry("as given");
  errors.Add(7, "after an entry");
  EXPECT_EQ(errors.count(), 4);
  EXPECT_EQ(errors.ToStatus().message(),
            "s.json: 4 bad lines, nothing read:\n"
            "  sample 2 (line unknown): not an object\n"
            "  sample 3 (line unknown): not an object\n"
            "  as given\n"
            "  line 7: after an entry");
}

TEST(LineErrorsTest, WordingAndErrorInfoAreConfigurable) {
  util::LineErrorsOptions options;
  options.max_listed = 1;
  options.singular = "problem";
  options.plural = "problems";
  options.outcome = "nothing merged";
  options.error_field = "merge";
  util::LineErrors errors("merge", options);
  errors.AddEntry("a.csv:2: [empty] x is empty");
  errors.AddEntry("b.csv:2: [empty] y is empty");
  errors.AddEntry("b.csv:3: [empty] y is empty");
  const absl::Status s = errors.ToStatus();
  EXPECT_EQ(s.message(),
            "merge: 3 problems, nothing merged:\n"
            "  a.csv:2: [empty] x is empty\n"
            "  ... and 2 more problems");
  EXPECT_EQ(util::ErrorReason(s), util::kReasonInvalidValue);
  EXPECT_EQ(util::ErrorField(s), "merge");
}

TEST(LineErrorsTest, NothingListedWithACapOfZero) {
  util::LineErrorsOptions options;
  options.max_listed = 0;
  util::LineErrors errors("z.csv", options);
  errors.Add(2, "bad");
  errors.Add(3, "bad");
  EXPECT_EQ(errors.ToStatus().message(),
            "z.csv: 2 bad lines, nothing read:\n  ... and 2 more bad lines");
}

}  // namespace
}  // namespace d2delta::util
