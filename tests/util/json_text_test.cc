#include "d2delta/util/json_text.h"

#include <string>

#include "gtest/gtest.h"

namespace d2delta::util {
namespace {

// Truth: RFC 8259 section 7 (the escapes a JSON string needs).

TEST(JsonQuoteTest, PlainTextIsOnlyQuoted) {
  EXPECT_EQ(util::JsonQuote(""), "\"\"");
  EXPECT_EQ(util::JsonQuote("theta1 = 0.5 rad"), "\"theta1 = 0.5 rad\"");
}

TEST(JsonQuoteTest, QuoteAndBackslashAreEscaped) {
  EXPECT_EQ(util::JsonQuote("a\"b"), R"("a\"b")");
  EXPECT_EQ(util::JsonQuote("C:\\cell"), R"("C:\\cell")");
  EXPECT_EQ(util::JsonQuote("\\\""), R"("\\\"")");
}

TEST(JsonQuoteTest, ControlCharactersAreEscaped) {
  EXPECT_EQ(util::JsonQuote("a\nb\tc\rd"), R"("a\nb\tc\rd")");
  EXPECT_EQ(util::JsonQuote(std::string("\x01\x1f", 2)), R"("\u0001\u001f")");
  EXPECT_EQ(util::JsonQuote(std::string("\0", 1)), R"("\u0000")");
  // U+0020 and above are not control characters.
  EXPECT_EQ(util::JsonQuote(" ~"), "\" ~\"");
}

TEST(JsonQuoteTest, Utf8PassesThrough) {
  EXPECT_EQ(util::JsonQuote("\xce\xb8\xe2\x82\x81"),
            "\"\xce\xb8\xe2\x82\x81\"");
}

}  // namespace
}  // namespace d2delta::util
