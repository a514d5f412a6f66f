#ifndef D2DELTA_CALIBRATION_SRC_JSON_WRITER_H_
#define D2DELTA_CALIBRATION_SRC_JSON_WRITER_H_

// Internal: a small pretty-printing JSON writer. Numbers are written with 17
// significant digits (they read back exactly); non-finite numbers as null.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/string_view.h"

namespace d2delta::calibration::internal {

class JsonWriter {
 public:
  /// `inline_container`: keep the container's elements on one line.
  void BeginObject(bool inline_container = false);
  void EndObject();
  void BeginArray(bool inline_container = false);
  void EndArray();
  /// The key of the next value inside an object.
  void Key(absl::string_view key);
  void Number(double value);
  void Int(int64_t value);
  void Bool(bool value);
  void String(absl::string_view value);
  void Null();
  /// An inline array of numbers.
  void Numbers(const std::vector<double>& values);

  /// The text written so far (complete once every container is closed).
  const std::string& str() const { return out_; }

 private:
  struct Level {
    bool is_inline = false;
    bool empty = true;
  };
  void BeforeValue();
  void Open(char bracket, bool inline_container);
  void Close(char bracket);
  void NewLine();

  std::string out_;
  std::vector<Level> stack_;
  bool after_key_ = false;
};

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_JSON_WRITER_H_
