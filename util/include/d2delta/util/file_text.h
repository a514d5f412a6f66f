#ifndef D2DELTA_UTIL_FILE_TEXT_H_
#define D2DELTA_UTIL_FILE_TEXT_H_

/// @file
/// Whole-file reads with one error wording for every reader (config,
/// tokens, certificates, state files, d2ctl's inputs).

#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace d2delta::util {

/// The bytes of the file at `path`, as they are (no newline translation).
/// @param what names the file in the error ("config file", "poses file").
/// @returns the errno's code (NOT_FOUND for a missing file,
///   PERMISSION_DENIED for EACCES, ...) with the message
///   `WHAT "PATH" cannot be read: STRERROR`.
absl::StatusOr<std::string> ReadFileText(const std::string& path,
                                         absl::string_view what = "file");

/// As ReadFileText, but a file that does not exist (ENOENT) is
/// std::nullopt rather than an error: for state files that appear only once
/// something was saved. Any other failure (no permission, a directory) is
/// still an error, so a file that exists is never taken for "nothing saved".
absl::StatusOr<std::optional<std::string>> ReadFileIfExists(
    const std::string& path, absl::string_view what = "file");

}  // namespace d2delta::util

#endif  // D2DELTA_UTIL_FILE_TEXT_H_
