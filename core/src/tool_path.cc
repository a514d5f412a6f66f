#include "d2delta/core/tool_path.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

absl::Status Invalid(const std::string& field, const std::string& message) {
  return util::WithErrorInfo(absl::InvalidArgumentError(message),
                             util::kReasonInvalidValue, field);
}

absl::Status FinitePoint(const std::string& field, ToolPoint p) {
  if (absl::Status s = CheckFinite((field + ".x_mm").c_str(), p.x_mm);
      !s.ok()) {
    return s;
  }
  return CheckFinite((field + ".y_mm").c_str(), p.y_mm);
}

Point2Mm Unit(Point2Mm v) { return (1.0 / Norm(v)) * v; }

}  // namespace

void ToolPath::Add(Piece piece) {
  piece.s0_mm = length_mm_;
  length_mm_ += piece.length_mm;
  pieces_.push_back(piece);
}

absl::StatusOr<ToolPath> ToolPath::Line(ToolPoint start, ToolPoint end) {
  if (absl::Status s = FinitePoint("start", start); !s.ok()) return s;
  if (absl::Status s = FinitePoint("end", end); !s.ok()) return s;
  const double len = Norm(end - start);
  if (!(len > 0.0)) {
    return Invalid("end", "a line needs two different end points");
  }
  ToolPath path;
  Piece p;
  p.start = start;
  p.direction = Unit(end - start);
  p.length_mm = len;
  path.Add(p);
  path.vertex_s_mm_ = {0.0, path.length_mm_};
  return path;
}

absl::StatusOr<ToolPath> ToolPath::Arc(const CircularArc& arc) {
  if (absl::Status s = FinitePoint("center", arc.center); !s.ok()) return s;
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"radius_mm", arc.radius_mm},
        {"start_angle_rad", arc.start_angle_rad},
        {"sweep_rad", arc.sweep_rad}}) {
    if (absl::Status s = CheckFinite(field, value); !s.ok()) return s;
  }
  if (!(arc.radius_mm > 0.0)) {
    return Invalid("radius_mm", absl::StrCat("radius_mm = ", Num(arc.radius_mm),
                                             " must be > 0"));
  }
  if (arc.sweep_rad == 0.0) {
    return Invalid("sweep_rad", "sweep_rad = 0: an arc must turn");
  }
  ToolPath path;
  Piece p;
  p.is_arc = true;
  p.center = arc.center;
  p.radius_mm = arc.radius_mm;
  p.start_angle_rad = arc.start_angle_rad;
  p.sign = arc.sweep_rad > 0.0 ? 1.0 : -1.0;
  p.length_mm = arc.radius_mm * std::fabs(arc.sweep_rad);
  path.Add(p);
  path.vertex_s_mm_ = {0.0, path.length_mm_};
  return path;
}

absl::StatusOr<ToolPath> ToolPath::Circle(ToolPoint center, double radius_mm,
                                          double start_angle_rad,
                                          double turns) {
  if (absl::Status s = CheckFinite("turns", turns); !s.ok()) return s;
  if (turns == 0.0) return Invalid("turns", "turns = 0: a circle must turn");
  return Arc({center, radius_mm, start_angle_rad, 2.0 * M_PI * turns});
}

absl::StatusOr<ToolPath> ToolPath::Waypoints(
    const std::vector<ToolPoint>& points, double blend_mm) {
  if (points.size() < 2) {
    return Invalid("waypoints", absl::StrCat("a path needs at least two "
                                             "waypoints, got ",
                                             points.size()));
  }
  if (!std::isfinite(blend_mm) || blend_mm < 0.0) {
    return Invalid("blend_mm", absl::StrCat("blend_mm = ", Num(blend_mm),
                                            " must be finite and >= 0"));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const std::string field = absl::StrCat("waypoints[", i, "]");
    if (absl::Status s = FinitePoint(field, points[i]); !s.ok()) return s;
    if (i > 0 && !(Norm(points[i] - points[i - 1]) > 0.0)) {
      return Invalid(field, absl::StrCat(field, " repeats waypoint ", i - 1));
    }
  }
  ToolPath path;
  path.vertex_s_mm_.push_back(0.0);
  ToolPoint cursor = points[0];
  for (size_t i = 1; i < points.size(); ++i) {
    const ToolPoint corner = points[i];
    const Point2Mm u1 = Unit(corner - points[i - 1]);
    double t = 0.0, rho = 0.0, phi = 0.0, turn = 1.0;
    Point2Mm u2{};
    if (i + 1 < points.size()) {
      u2 = Unit(points[i + 1] - corner);
      phi = std::atan2(std::fabs(Cross(u1, u2)), Dot(u1, u2));  // turn angle
      if (phi > M_PI - 1e-9) {
        return Invalid(absl::StrCat("waypoints[", i, "]"),
                       absl::StrCat("the path reverses at waypoints[", i,
                                    "]: split it into two motions"));
      }
      turn = Cross(u1, u2) >= 0.0 ? 1.0 : -1.0;
      const double half_prev = 0.5 * Norm(corner - points[i - 1]);
      const double half_next = 0.5 * Norm(points[i + 1] - corner);
      t = std::min({blend_mm, half_prev, half_next});
      if (phi < 1e-12) t = 0.0;  // straight on: nothing to round
      rho = t > 0.0 ? t / std::tan(0.5 * phi) : 0.0;
    }
    const ToolPoint line_end = corner - t * u1;
    if (Norm(line_end - cursor) > 0.0) {
      Piece line;
      line.start = cursor;
      line.direction = u1;
      line.length_mm = Norm(line_end - cursor);
      path.Add(line);
    }
    cursor = line_end;
    if (rho > 0.0) {
      // The tangent arc: its centre lies on the inner normal of u1.
      const Point2Mm normal = turn * Point2Mm{-u1.y_mm, u1.x_mm};
      Piece arc;
      arc.is_arc = true;
      arc.center = line_end + rho * normal;
      arc.radius_mm = rho;
      const Point2Mm r0 = line_end - arc.center;
      arc.start_angle_rad = std::atan2(r0.y_mm, r0.x_mm);
      arc.sign = turn;
      arc.length_mm = rho * phi;
      path.vertex_s_mm_.push_back(path.length_mm_ + 0.5 * arc.length_mm);
      path.Add(arc);
      cursor = corner + t * u2;
    } else {
      path.vertex_s_mm_.push_back(path.length_mm_);  // sharp corner, or end
    }
  }
  return path;
}

PathPoint ToolPath::At(double s_mm) const {
  s_mm = std::clamp(s_mm, 0.0, length_mm_);
  // The last piece that starts at or before s.
  auto it =
      std::upper_bound(pieces_.begin(), pieces_.end(), s_mm,
                       [](double s, const Piece& p) { return s < p.s0_mm; });
  const Piece& p = *(it == pieces_.begin() ? it : std::prev(it));
  const double local = std::min(s_mm - p.s0_mm, p.length_mm);
  if (!p.is_arc) {
    return {p.start + local * p.direction, p.direction, 0.0};
  }
  const double angle = p.start_angle_rad + p.sign * local / p.radius_mm;
  const double c = std::cos(angle), s = std::sin(angle);
  return {{p.center.x_mm + p.radius_mm * c, p.center.y_mm + p.radius_mm * s},
          {-p.sign * s, p.sign * c},
          p.sign / p.radius_mm};
}

std::vector<double> ToolPath::Breakpoints() const {
  std::vector<double> out;
  for (size_t i = 1; i < pieces_.size(); ++i) out.push_back(pieces_[i].s0_mm);
  return out;
}

UnitSpeedPath ToolPath::AsUnitSpeedPath() const {
  UnitSpeedPath u;
  u.length_mm = length_mm_;
  const ToolPath copy = *this;
  u.point_at = [copy](double s) { return copy.At(s).position; };
  return u;
}

}  // namespace d2delta::core
