#include "d2delta/core/json_text.h"

#include <string>

#include "gtest/gtest.h"

namespace d2delta::core {
namespace {

// Truth: RFC 8259 section 7 (the escapes a JSON string needs).

TEST(JsonQuoteTest, PlainTextIsOnlyQuoted) {
  EXPECT_EQ(JsonQuote(""), "\"\"");
  EXPECT_EQ(JsonQuote("theta1 = 0.5 rad"), "\"theta1 = 0.5 rad\"");
}

TEST(JsonQuoteTest, QuoteAndBackslashAreEscaped) {
  EXPECT_EQ(JsonQuote("a\"b"), R"("a\"b")");
  EXPECT_EQ(JsonQuote("C:\\cell"), R"("C:\\cell")");
  EXPECT_EQ(JsonQuote("\\\""), R"("\\\"")");
}

TEST(JsonQuoteTest, ControlCharactersAreEscaped) {
  EXPECT_EQ(JsonQuote("a\nb\tc\rd"), R"("a\nb\tc\rd")");
  EXPECT_EQ(JsonQuote(std::string("\x01\x1f", 2)), R"("\u0001\u001f")");
  EXPECT_EQ(JsonQuote(std::string("\0", 1)), R"("\u0000")");
  // U+0020 and above are not control characters.
  EXPECT_EQ(JsonQuote(" ~"), "\" ~\"");
}

TEST(JsonQuoteTest, Utf8PassesThrough) {
  EXPECT_EQ(JsonQuote("\xce\xb8\xe2\x82\x81"), "\"\xce\xb8\xe2\x82\x81\"");
}

}  // namespace
}  // namespace d2delta::core
