#include "d2delta/util/file_text.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace d2delta::util {
namespace {

absl::Status ReadError(int error_number, const std::string& path,
                       absl::string_view what) {
  return absl::Status(absl::ErrnoToStatusCode(error_number),
                      absl::StrCat(what, " \"", path, "\" cannot be read: ",
                                   std::strerror(error_number)));
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// Reads `path`; *error_number is 0 on success.
std::string Read(const std::string& path, int* error_number) {
  *error_number = 0;
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (f == nullptr) {
    *error_number = errno;
    return "";
  }
  std::string text;
  char buffer[1 << 14];
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof(buffer), f.get());
    text.append(buffer, n);
    if (n < sizeof(buffer)) break;
  }
  // fopen succeeds on a directory; the read then fails with EISDIR.
  if (std::ferror(f.get())) *error_number = errno != 0 ? errno : EIO;
  return text;
}

}  // namespace

absl::StatusOr<std::string> ReadFileText(const std::string& path,
                                         absl::string_view what) {
  int error_number = 0;
  std::string text = Read(path, &error_number);
  if (error_number != 0) return ReadError(error_number, path, what);
  return text;
}

absl::StatusOr<std::optional<std::string>> ReadFileIfExists(
    const std::string& path, absl::string_view what) {
  int error_number = 0;
  std::string text = Read(path, &error_number);
  if (error_number == ENOENT) return std::optional<std::string>();
  if (error_number != 0) return ReadError(error_number, path, what);
  return std::optional<std::string>(std::move(text));
}

}  // namespace d2delta::util
