// The result file (docs/calibration.md, "The result file").

#include "d2delta/calibration/result_json.h"

#include <google/protobuf/util/json_util.h>

#include <string>

#include "absl/strings/str_cat.h"

namespace d2delta::calibration {
namespace {

namespace pb = google::protobuf;

absl::Status Invalid(absl::string_view source, absl::string_view message) {
  return absl::InvalidArgumentError(absl::StrCat(source, ": ", message));
}

}  // namespace

std::string ResultToJson(const v1::CalibrationResult& result) {
  pb::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  o.add_whitespace = true;
  std::string out;
  // Cannot fail for a valid message (no Any, no out-of-range Duration: the
  // solve takes seconds).
  (void)pb::util::MessageToJsonString(result, &out, o);
  return out;
}

absl::StatusOr<v1::CalibrationResult> ResultFromJson(absl::string_view text,
                                                     absl::string_view source) {
  v1::CalibrationResult r;
  const pb::util::Status strict = pb::util::JsonStringToMessage(
      pb::StringPiece(text.data(), text.size()), &r);
  if (strict.ok()) {
    if (r.format() != kResultFormat) {
      return Invalid(
          source, absl::StrCat("not a calibration result (format '", r.format(),
                               "', expected '", kResultFormat, "')"));
    }
    return r;
  }
  // The legacy format's keys that matter have the same names and JSON types
  // as this message's fields; its other keys, and the words it used for
  // enums ("ok", "down"), are skipped by a lenient parse
  // (tests/calibration/result_proto_test.cc reads such a file).
  pb::util::JsonParseOptions lenient;
  lenient.ignore_unknown_fields = true;
  v1::CalibrationResult legacy;
  if (pb::util::JsonStringToMessage(pb::StringPiece(text.data(), text.size()),
                                    &legacy, lenient)
          .ok() &&
      legacy.format() == kLegacyResultFormat) {
    v1::CalibrationResult out;
    out.set_format(kLegacyResultFormat);
    *out.mutable_calibrated_geometry() = legacy.calibrated_geometry();
    out.mutable_calibrated_geometry()->clear_assembly_mode();
    out.mutable_calibrated_geometry()->clear_working_mode();
    *out.mutable_device_frame() = legacy.device_frame();
    return out;
  }
  return Invalid(source, absl::StrCat("not a calibration result: ",
                                      std::string(strict.message().data(),
                                                  strict.message().size())));
}

bool IsLegacyResult(const v1::CalibrationResult& result) {
  return result.format() == kLegacyResultFormat;
}

}  // namespace d2delta::calibration
