#ifndef D2DELTA_RUNTIME_SRC_ATOMIC_FILE_H_
#define D2DELTA_RUNTIME_SRC_ATOMIC_FILE_H_

// Internal: state files that are never half-written.

#include <string>

#include "absl/status/status.h"

namespace d2delta::runtime::internal {

/// Writes `text` to `path` + ".tmp", flushes it to the disk (fsync), then
/// renames it over `path`: a reader (or a restart after a crash) sees the
/// old file or the new one, never a mix. @return INTERNAL naming the file
/// and the system error; `path` is unchanged then.
absl::Status WriteFileAtomically(const std::string& path,
                                 const std::string& text);

}  // namespace d2delta::runtime::internal

#endif  // D2DELTA_RUNTIME_SRC_ATOMIC_FILE_H_
