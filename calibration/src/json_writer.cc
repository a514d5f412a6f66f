#include "json_writer.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/util/json_text.h"

namespace d2delta::calibration::internal {

using util::JsonQuote;

void JsonWriter::NewLine() {
  out_ += '\n';
  out_.append(2 * stack_.size(), ' ');
}

void JsonWriter::BeforeValue() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (stack_.empty()) return;
  Level& level = stack_.back();
  if (!level.empty) out_ += level.is_inline ? ", " : ",";
  if (!level.is_inline) NewLine();
  level.empty = false;
}

void JsonWriter::Open(char bracket, bool inline_container) {
  BeforeValue();
  out_ += bracket;
  const bool parent_inline = !stack_.empty() && stack_.back().is_inline;
  stack_.push_back({inline_container || parent_inline, true});
}

void JsonWriter::Close(char bracket) {
  const Level level = stack_.back();
  stack_.pop_back();
  if (!level.is_inline && !level.empty) NewLine();
  out_ += bracket;
  if (stack_.empty()) out_ += '\n';
}

void JsonWriter::BeginObject(bool inline_container) {
  Open('{', inline_container);
}
void JsonWriter::EndObject() { Close('}'); }
void JsonWriter::BeginArray(bool inline_container) {
  Open('[', inline_container);
}
void JsonWriter::EndArray() { Close(']'); }

void JsonWriter::Key(absl::string_view key) {
  BeforeValue();
  out_ += util::JsonQuote(key);
  out_ += ": ";
  after_key_ = true;
}

void JsonWriter::Number(double value) {
  BeforeValue();
  if (!std::isfinite(value)) {
    out_ += "null";
  } else {
    // The shortest of 15, 16, 17 significant digits that reads back exactly.
    std::string text;
    for (int digits = 15; digits <= 17; ++digits) {
      text = absl::StrFormat("%.*g", digits, value);
      if (std::strtod(text.c_str(), nullptr) == value) break;
    }
    out_ += text;
  }
}

void JsonWriter::Int(int64_t value) {
  BeforeValue();
  absl::StrAppend(&out_, value);
}

void JsonWriter::Bool(bool value) {
  BeforeValue();
  out_ += value ? "true" : "false";
}

void JsonWriter::String(absl::string_view value) {
  BeforeValue();
  out_ += util::JsonQuote(value);
}

void JsonWriter::Null() {
  BeforeValue();
  out_ += "null";
}

void JsonWriter::Numbers(const std::vector<double>& values) {
  BeginArray(true);
  for (const double v : values) Number(v);
  EndArray();
}

}  // namespace d2delta::calibration::internal
