#ifndef D2DELTA_RUNTIME_CELL_STORE_H_
#define D2DELTA_RUNTIME_CELL_STORE_H_

/// @file
/// The cell's taught points, work frames and tool offset, kept in
/// STATE_DIR/cell.json. Every change is validated, written to the file
/// (write-to-temporary, fsync, rename) and only then made visible, so what
/// callers see is always what a restart would load. Readers take an
/// immutable snapshot (one per call). docs/operating.md.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/frames.h"
#include "d2delta/core/types.h"

namespace d2delta::runtime {

struct TaughtPointRecord {
  core::JointAngles joints;  ///< The truth: a pose.
  core::ToolPoint tool;      ///< Point o by FK when taught (for display).
  int64_t create_unix_ns = 0;
};

/// One consistent view of the cell data.
struct CellData {
  std::map<std::string, TaughtPointRecord> points;
  std::map<std::string, core::WorkFrame> frames;
  core::ToolOffset tool_offset;

  /// The frame called `name` ("" is the robot frame). @return NOT_FOUND
  /// naming `field` and the known frames.
  absl::StatusOr<core::WorkFrame> Frame(const std::string& field,
                                        const std::string& name) const;
  /// @return NOT_FOUND naming `field`.
  absl::StatusOr<TaughtPointRecord> Point(const std::string& field,
                                          const std::string& name) const;
};

class CellStore {
 public:
  /// Loads STATE_DIR/cell.json (none: empty). @return DATA_LOSS naming the
  /// file when it cannot be parsed or holds invalid entries (the server
  /// then refuses to start rather than lose the taught points).
  static absl::StatusOr<std::unique_ptr<CellStore>> Open(
      const std::string& state_dir);

  std::shared_ptr<const CellData> Snapshot() const;

  /// @return INVALID_ARGUMENT for a bad name or non-finite joints,
  ///   ALREADY_EXISTS unless `replace`, INTERNAL if it cannot be written.
  absl::Status PutPoint(const std::string& name, const TaughtPointRecord& p,
                        bool replace);
  /// @return NOT_FOUND, ALREADY_EXISTS (the new name), INVALID_ARGUMENT.
  absl::StatusOr<TaughtPointRecord> RenamePoint(const std::string& from,
                                                const std::string& to);
  absl::Status DeletePoint(const std::string& name);
  absl::Status PutFrame(const std::string& name, const core::WorkFrame& frame,
                        bool replace);
  absl::Status DeleteFrame(const std::string& name);
  absl::Status SetToolOffset(const core::ToolOffset& offset);

  /// STATE_DIR/cell.json.
  const std::string& path() const { return path_; }

 private:
  explicit CellStore(std::string path) : path_(std::move(path)) {}
  /// Writes `next`, then publishes it. mu_ held.
  absl::Status Commit(CellData next);

  const std::string path_;
  mutable std::mutex mu_;
  std::shared_ptr<const CellData> data_ = std::make_shared<CellData>();
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_CELL_STORE_H_
