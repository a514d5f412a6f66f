#include "d2delta/runtime/cell_store.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <filesystem>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "atomic_file.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/runtime/convert.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/file_text.h"

namespace d2delta::runtime {
namespace {

absl::Status NotFound(const std::string& field, const std::string& what,
                      const std::string& name, const std::string& known) {
  return util::Error(absl::NotFoundError(absl::StrCat(
                         field, ": no ", what, " \"", name,
                         "\" (known: ", known.empty() ? "none" : known, ")")),
                     util::kReasonUnknownName, {{util::kMetaValue, name}},
                     field);
}

absl::Status Taken(const std::string& field, const std::string& message) {
  return util::WithErrorInfo(absl::AlreadyExistsError(message),
                             util::kReasonNameTaken, field);
}

template <typename Map>
std::string Names(const Map& m) {
  std::string out;
  for (const auto& [name, unused] : m) {
    absl::StrAppend(&out, out.empty() ? "" : ", ", name);
  }
  return out;
}

absl::Status FiniteJoints(const std::string& field, core::JointAngles q) {
  if (std::isfinite(q.theta1_rad) && std::isfinite(q.theta4_rad)) {
    return absl::OkStatus();
  }
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(field, " must be finite")),
      util::kReasonInvalidValue, field);
}

config::v1::CellState CellStateProto(const CellData& d) {
  config::v1::CellState out;
  for (const auto& [name, p] : d.points) {
    v1::TaughtPoint* t = out.add_points();
    t->set_point_id(name);
    *t->mutable_joints() = runtime::ToProto(p.joints);
    *t->mutable_tool() = runtime::ToProto(p.tool);
    t->mutable_create_time()->set_seconds(p.create_unix_ns / 1'000'000'000);
    t->mutable_create_time()->set_nanos(
        static_cast<int32_t>(p.create_unix_ns % 1'000'000'000));
  }
  for (const auto& [name, f] : d.frames) {
    v1::WorkFrame* w = out.add_frames();
    w->set_frame_id(name);
    w->set_x_mm(f.x_mm);
    w->set_y_mm(f.y_mm);
    w->set_rotation_rad(f.rotation_rad);
  }
  out.mutable_tool_offset()->set_x_mm(d.tool_offset.x_mm);
  out.mutable_tool_offset()->set_y_mm(d.tool_offset.y_mm);
  return out;
}

absl::StatusOr<CellData> CellDataFromProto(const config::v1::CellState& c) {
  CellData d;
  for (int i = 0; i < c.points_size(); ++i) {
    const v1::TaughtPoint& t = c.points(i);
    const std::string field = absl::StrCat("points[", i, "]");
    if (absl::Status s =
            core::ValidateCellName(field + ".point_id", t.point_id());
        !s.ok()) {
      return s;
    }
    TaughtPointRecord p;
    p.joints = runtime::FromProto(t.joints());
    p.tool = runtime::FromProto(t.tool());
    p.create_unix_ns =
        t.create_time().seconds() * 1'000'000'000 + t.create_time().nanos();
    if (absl::Status s = FiniteJoints(field + ".joints", p.joints); !s.ok()) {
      return s;
    }
    if (!d.points.emplace(t.point_id(), p).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": point \"", t.point_id(), "\" twice"));
    }
  }
  for (int i = 0; i < c.frames_size(); ++i) {
    const v1::WorkFrame& w = c.frames(i);
    const std::string field = absl::StrCat("frames[", i, "]");
    if (absl::Status s =
            core::ValidateCellName(field + ".frame_id", w.frame_id());
        !s.ok()) {
      return s;
    }
    const core::WorkFrame f{w.x_mm(), w.y_mm(), w.rotation_rad()};
    if (absl::Status s = f.Validate(field); !s.ok()) return s;
    if (!d.frames.emplace(w.frame_id(), f).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": frame \"", w.frame_id(), "\" twice"));
    }
  }
  d.tool_offset = {c.tool_offset().x_mm(), c.tool_offset().y_mm()};
  if (absl::Status s = d.tool_offset.Validate("tool_offset"); !s.ok()) {
    return s;
  }
  return d;
}

}  // namespace

absl::StatusOr<core::WorkFrame> CellData::Frame(const std::string& field,
                                                const std::string& name) const {
  if (name.empty()) return core::WorkFrame{};
  auto it = frames.find(name);
  if (it == frames.end())
    return NotFound(field, "work frame", name, Names(frames));
  return it->second;
}

absl::StatusOr<TaughtPointRecord> CellData::Point(
    const std::string& field, const std::string& name) const {
  auto it = points.find(name);
  if (it == points.end()) {
    return NotFound(field, "taught point", name, Names(points));
  }
  return it->second;
}

absl::StatusOr<std::unique_ptr<CellStore>> CellStore::Open(
    const std::string& state_dir) {
  std::unique_ptr<CellStore> store(new CellStore(state_dir + "/cell.json"));
  absl::StatusOr<std::optional<std::string>> text =
      util::ReadFileIfExists(store->path_, "cell state file");
  if (!text.ok()) return text.status();
  if (!text->has_value()) return store;  // nothing taught yet
  config::v1::CellState state;
  google::protobuf::util::JsonParseOptions o;
  o.ignore_unknown_fields = false;
  if (auto s = google::protobuf::util::JsonStringToMessage(**text, &state, o);
      !s.ok()) {
    return absl::DataLossError(absl::StrCat(
        store->path_, " cannot be read (", std::string(s.message()),
        "); fix or move it away: it holds the taught points and frames"));
  }
  absl::StatusOr<CellData> data = CellDataFromProto(state);
  if (!data.ok()) {
    return absl::DataLossError(
        absl::StrCat(store->path_, ": ", data.status().message()));
  }
  store->data_ = std::make_shared<const CellData>(*std::move(data));
  return store;
}

std::shared_ptr<const CellData> CellStore::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return data_;
}

absl::Status CellStore::Commit(CellData next) {
  std::string json;
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(CellStateProto(next), &json,
                                                    o);
  std::error_code ec;
  std::filesystem::create_directories(
      std::filesystem::path(path_).parent_path(), ec);
  if (absl::Status s = internal::WriteFileAtomically(path_, json); !s.ok()) {
    return s;
  }
  data_ = std::make_shared<const CellData>(std::move(next));
  return absl::OkStatus();
}

absl::Status CellStore::PutPoint(const std::string& name,
                                 const TaughtPointRecord& p, bool replace) {
  if (absl::Status s = core::ValidateCellName("point_id", name); !s.ok()) {
    return s;
  }
  if (absl::Status s = FiniteJoints("joints", p.joints); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  if (!replace && data_->points.count(name) != 0) {
    return Taken("point_id",
                 absl::StrCat("point_id: a taught point \"", name,
                              "\" exists (set replace to overwrite it, or "
                              "delete it first)"));
  }
  CellData next = *data_;
  next.points[name] = p;
  return Commit(std::move(next));
}

absl::StatusOr<TaughtPointRecord> CellStore::RenamePoint(
    const std::string& from, const std::string& to) {
  if (absl::Status s = core::ValidateCellName("new_point_id", to); !s.ok()) {
    return s;
  }
  std::lock_guard<std::mutex> lock(mu_);
  absl::StatusOr<TaughtPointRecord> p = data_->Point("point_id", from);
  if (!p.ok()) return p.status();
  if (from == to) return p;
  if (data_->points.count(to) != 0) {
    return Taken("new_point_id", absl::StrCat("new_point_id: a taught point \"",
                                              to, "\" exists already"));
  }
  CellData next = *data_;
  next.points.erase(from);
  next.points[to] = *p;
  if (absl::Status s = Commit(std::move(next)); !s.ok()) return s;
  return p;
}

absl::Status CellStore::DeletePoint(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  if (absl::StatusOr<TaughtPointRecord> p = data_->Point("point_id", name);
      !p.ok()) {
    return p.status();
  }
  CellData next = *data_;
  next.points.erase(name);
  return Commit(std::move(next));
}

absl::Status CellStore::PutFrame(const std::string& name,
                                 const core::WorkFrame& frame, bool replace) {
  if (absl::Status s = core::ValidateCellName("frame.frame_id", name);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = frame.Validate("frame"); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  if (!replace && data_->frames.count(name) != 0) {
    return Taken("frame.frame_id",
                 absl::StrCat("frame.frame_id: a work frame \"", name,
                              "\" exists (set replace to overwrite it, or "
                              "delete it first)"));
  }
  CellData next = *data_;
  next.frames[name] = frame;
  return Commit(std::move(next));
}

absl::Status CellStore::DeleteFrame(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  if (name.empty()) {
    return util::WithErrorInfo(absl::InvalidArgumentError("frame_id is empty"),
                               util::kReasonInvalidValue, "frame_id");
  }
  if (absl::StatusOr<core::WorkFrame> f = data_->Frame("frame_id", name);
      !f.ok()) {
    return f.status();
  }
  CellData next = *data_;
  next.frames.erase(name);
  return Commit(std::move(next));
}

absl::Status CellStore::SetToolOffset(const core::ToolOffset& offset) {
  if (absl::Status s = offset.Validate("tool_offset"); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  CellData next = *data_;
  next.tool_offset = offset;
  return Commit(std::move(next));
}

}  // namespace d2delta::runtime
