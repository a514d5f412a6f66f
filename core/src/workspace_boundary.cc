#include "d2delta/core/workspace_boundary.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "arm_math.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

// The constraints that bound the valid joint region Q. Box constraints are
// in rad; the others are sines of angles (dimensionless), positive inside.
enum JointConstraint {
  kQ1Min = 0,
  kQ1Max,
  kQ4Min,
  kQ4Max,
  kLeftMode,   // left arm: configured elbow mode with the Type-1 margin
  kRightMode,  // right arm: same
  kType2,      // FK exists with the Type-2 margin
  kNumJointConstraints
};

bool IsTheta1Box(int k) { return k == kQ1Min || k == kQ1Max; }
bool IsTheta4Box(int k) { return k == kQ4Min || k == kQ4Max; }
bool IsBox(int k) { return IsTheta1Box(k) || IsTheta4Box(k); }

struct JointQ {
  double q1 = 0.0, q4 = 0.0;
};

class JointField {
 public:
  JointField(const RobotGeometry& g, const BoundaryOptions& o)
      : g_(g),
        sin_m1_(o.apply_singularity_margins ? std::sin(o.margins.type1_rad)
                                            : 0.0),
        sin_m2_(o.apply_singularity_margins ? std::sin(o.margins.type2_rad)
                                            : 0.0) {}

  std::array<double, kNumJointConstraints> All(JointQ q) const {
    const JointLimits& lim = g_.limits();
    std::array<double, kNumJointConstraints> v{};
    v[kQ1Min] = q.q1 - lim.theta1_min_rad;
    v[kQ1Max] = lim.theta1_max_rad - q.q1;
    v[kQ4Min] = q.q4 - lim.theta4_min_rad;
    v[kQ4Max] = lim.theta4_max_rad - q.q4;
    const Point2Mm hb = internal::HalfBar(g_);
    const Point2Mm f = internal::LeftElbow(g_, g_.Theta1FromJoint(q.q1));
    const Point2Mm c = internal::RightElbow(g_, g_.Theta4FromJoint(q.q4));
    const internal::CircleIntersection hit =
        internal::IntersectCircles(f + hb, g_.l2_mm(), c - hb, g_.l3_mm());
    if (!hit.meets) {
      // Continuous with the sine below at tangency (both are 0 there).
      const double out =
          -(hit.too_far_mm + hit.too_close_mm) / (g_.l2_mm() + g_.l3_mm()) -
          sin_m2_;
      v[kLeftMode] = v[kRightMode] = v[kType2] = out;
      return v;
    }
    const ToolPoint o = hit.Point(Sign(g_.assembly_mode()));
    const Point2Mm e = o - hb;
    const Point2Mm d = o + hb;
    const WorkingMode mode = g_.working_mode();
    v[kLeftMode] = LeftSign(mode.left) * Cross(f - g_.a(), e - f) /
                       (g_.l1_mm() * g_.l2_mm()) -
                   sin_m1_;
    v[kRightMode] = RightSign(mode.right) * Cross(c - g_.b(), d - c) /
                        (g_.l4_mm() * g_.l3_mm()) -
                    sin_m1_;
    v[kType2] = Sign(g_.assembly_mode()) * Cross(e - f, d - c) /
                    (g_.l2_mm() * g_.l3_mm()) -
                sin_m2_;
    return v;
  }

  // The field (min of all) and which constraint attains it.
  std::pair<double, int> Min(JointQ q) const {
    const auto v = All(q);
    int k = 0;
    for (int i = 1; i < kNumJointConstraints; ++i) {
      if (v[i] < v[k]) k = i;
    }
    return {v[k], k};
  }

 private:
  const RobotGeometry& g_;
  double sin_m1_, sin_m2_;
};

// A boundary vertex in joint space and the constraint active there.
struct Vertex {
  JointQ q;
  int active = 0;
};

// Bisection between `in` (field >= 0) and `out` (< 0), keeping the inside
// end so that FK exists at the result.
template <typename Fn>
Vertex Refine(const Fn& value, JointQ in, JointQ out) {
  std::pair<double, int> at_in = value(in);
  for (int it = 0; it < 60; ++it) {
    const JointQ mid = {0.5 * (in.q1 + out.q1), 0.5 * (in.q4 + out.q4)};
    const std::pair<double, int> v = value(mid);
    if (v.first >= 0.0) {
      in = mid;
      at_in = v;
    } else {
      out = mid;
    }
    if (in.q1 == out.q1 && in.q4 == out.q4) break;
  }
  return {in, at_in.second};
}

class Tracer {
 public:
  Tracer(const RobotGeometry& g, const BoundaryOptions& o, int n1, int n4)
      : g_(g), field_(g, o), n1_(n1), n4_(n4) {
    const JointLimits& lim = g.limits();
    h1_ = (lim.theta1_max_rad - lim.theta1_min_rad) / n1;
    h4_ = (lim.theta4_max_rad - lim.theta4_min_rad) / n4;
    // Nodes from min - h/2 to max + h/2: no node lies on a limit line, and
    // the outermost ring is outside the box.
    nx_ = n1 + 2;
    ny_ = n4 + 2;
    inside_.resize(static_cast<size_t>(nx_) * ny_);
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < ny_; ++j) {
        inside_[Index(i, j)] = field_.Min(Node(i, j)).first >= 0.0;
      }
    }
    h_vertex_.assign(static_cast<size_t>(nx_) * ny_, -1);
    v_vertex_.assign(static_cast<size_t>(nx_) * ny_, -1);
  }

  // Returns the boundary loops in joint space.
  std::vector<std::vector<JointQ>> Trace() {
    for (int i = 0; i + 1 < nx_; ++i) {
      for (int j = 0; j + 1 < ny_; ++j) TraceCell(i, j);
    }
    std::vector<std::vector<JointQ>> loops;
    std::vector<bool> used(vertices_.size(), false);
    for (size_t start = 0; start < vertices_.size(); ++start) {
      if (used[start] || next_[start] < 0) continue;
      std::vector<JointQ> loop;
      int v = static_cast<int>(start);
      while (v >= 0 && !used[v]) {
        used[v] = true;
        loop.push_back(vertices_[v].q);
        for (const JointQ& c : corners_[v]) loop.push_back(c);
        v = next_[v];
      }
      if (loop.size() >= 3) loops.push_back(std::move(loop));
    }
    return loops;
  }

 private:
  size_t Index(int i, int j) const { return static_cast<size_t>(i) * ny_ + j; }

  JointQ Node(int i, int j) const {
    const JointLimits& lim = g_.limits();
    return {lim.theta1_min_rad + (i - 0.5) * h1_,
            lim.theta4_min_rad + (j - 0.5) * h4_};
  }

  // Vertex on the edge between nodes a and b (exactly one inside).
  int EdgeVertex(std::vector<int>& cache, size_t key, int ai, int aj, int bi,
                 int bj) {
    if (cache[key] >= 0) return cache[key];
    JointQ in = Node(ai, aj), out = Node(bi, bj);
    if (!inside_[Index(ai, aj)]) std::swap(in, out);
    const Vertex v =
        Refine([this](JointQ q) { return field_.Min(q); }, in, out);
    vertices_.push_back(v);
    next_.push_back(-1);
    corners_.emplace_back();
    cache[key] = static_cast<int>(vertices_.size()) - 1;
    return cache[key];
  }

  void TraceCell(int i, int j) {
    // Corners counter-clockwise in (q1 right, q4 up): c0 c1 c2 c3.
    const int ci[4] = {i, i + 1, i + 1, i};
    const int cj[4] = {j, j, j + 1, j + 1};
    bool in[4];
    int count = 0;
    for (int k = 0; k < 4; ++k) {
      in[k] = inside_[Index(ci[k], cj[k])];
      count += in[k] ? 1 : 0;
    }
    if (count == 0 || count == 4) return;
    // Crossings in counter-clockwise order; exit = inside -> outside.
    int crossing[4];
    bool exit[4];
    int n = 0;
    for (int k = 0; k < 4; ++k) {
      const int k2 = (k + 1) % 4;
      if (in[k] == in[k2]) continue;
      int v;
      if (k == 0 || k == 2) {  // horizontal edge
        const int jj = cj[k];
        v = EdgeVertex(h_vertex_, Index(i, jj), i, jj, i + 1, jj);
      } else {  // vertical edge
        const int ii = ci[k];
        v = EdgeVertex(v_vertex_, Index(ii, j), ii, j, ii, j + 1);
      }
      crossing[n] = v;
      exit[n] = in[k];
      ++n;
    }
    // Pair each exit with the following entry when the inside connects
    // through the cell centre (saddle), else with the preceding entry. Both
    // rules agree when there are only two crossings. Segments go from the
    // exit to the entry: inside on the left.
    bool centre_inside = true;
    if (n == 4) {
      centre_inside =
          field_.Min({Node(i, j).q1 + 0.5 * h1_, Node(i, j).q4 + 0.5 * h4_})
              .first >= 0.0;
    }
    for (int k = 0; k < n; ++k) {
      if (!exit[k]) continue;
      const int entry = centre_inside ? (k + 1) % n : (k + n - 1) % n;
      Link(crossing[k], crossing[entry], i, j);
    }
  }

  // Segment a -> b inside cell (i, j); inserts the exact meeting point when
  // the two ends lie on different curves and one of them is a limit line.
  void Link(int a, int b, int i, int j) {
    next_[a] = b;
    const Vertex va = vertices_[a];
    const Vertex vb = vertices_[b];
    if (va.active == vb.active) return;
    const JointLimits& lim = g_.limits();
    auto box_value = [&lim](int k) {
      switch (k) {
        case kQ1Min:
          return lim.theta1_min_rad;
        case kQ1Max:
          return lim.theta1_max_rad;
        case kQ4Min:
          return lim.theta4_min_rad;
        default:
          return lim.theta4_max_rad;
      }
    };
    if (IsBox(va.active) && IsBox(vb.active)) {
      if (IsTheta1Box(va.active) == IsTheta1Box(vb.active)) return;
      const int k1 = IsTheta1Box(va.active) ? va.active : vb.active;
      const int k4 = IsTheta4Box(va.active) ? va.active : vb.active;
      corners_[a].push_back({box_value(k1), box_value(k4)});
      return;
    }
    if (!IsBox(va.active) && !IsBox(vb.active)) return;
    // One end on a limit line, the other on a curve: find where the curve
    // crosses that line within the cell.
    const Vertex& on_line = IsBox(va.active) ? va : vb;
    const int curve = IsBox(va.active) ? vb.active : va.active;
    const bool fixed_q1 = IsTheta1Box(on_line.active);
    const double fixed = box_value(on_line.active);
    const JointQ lo = Node(i, j), hi = Node(i + 1, j + 1);
    auto point = [&](double t) {
      return fixed_q1 ? JointQ{fixed, t} : JointQ{t, fixed};
    };
    auto curve_value = [&](JointQ q) {
      return std::pair<double, int>{field_.All(q)[curve], curve};
    };
    const double start = fixed_q1 ? on_line.q.q4 : on_line.q.q1;
    if (curve_value(point(start)).first < 0.0) return;
    for (double end : fixed_q1 ? std::array<double, 2>{lo.q4, hi.q4}
                               : std::array<double, 2>{lo.q1, hi.q1}) {
      if (curve_value(point(end)).first < 0.0) {
        const Vertex corner = Refine(curve_value, point(start), point(end));
        corners_[a].push_back(corner.q);
        return;
      }
    }
  }

  const RobotGeometry& g_;
  JointField field_;
  int n1_, n4_, nx_ = 0, ny_ = 0;
  double h1_ = 0.0, h4_ = 0.0;
  std::vector<bool> inside_;
  std::vector<int> h_vertex_, v_vertex_;
  std::vector<Vertex> vertices_;
  std::vector<int> next_;
  std::vector<std::vector<JointQ>> corners_;
};

// Largest tool-Jacobian norm over valid points of a coarse joint grid.
double MaxJacobianNorm(const RobotGeometry& g, const JointField& field) {
  const JointLimits& lim = g.limits();
  double best = 0.0;
  constexpr int kSteps = 32;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const JointQ q = {
          lim.theta1_min_rad +
              (lim.theta1_max_rad - lim.theta1_min_rad) * i / kSteps,
          lim.theta4_min_rad +
              (lim.theta4_max_rad - lim.theta4_min_rad) * j / kSteps};
      if (field.Min(q).first < 0.0) continue;
      absl::StatusOr<Matrix2> jac = ToolJacobian(g, JointAngles{q.q1, q.q4});
      if (!jac.ok()) continue;
      const double frob = std::sqrt(jac->m00 * jac->m00 + jac->m01 * jac->m01 +
                                    jac->m10 * jac->m10 + jac->m11 * jac->m11);
      best = std::fmax(best, frob);
    }
  }
  return best;
}

RectangleMm BoundingBox(const Polygon& p) {
  RectangleMm box{std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity()};
  for (const ToolPoint& v : p.vertices) {
    box.x_min_mm = std::fmin(box.x_min_mm, v.x_mm);
    box.x_max_mm = std::fmax(box.x_max_mm, v.x_mm);
    box.y_min_mm = std::fmin(box.y_min_mm, v.y_mm);
    box.y_max_mm = std::fmax(box.y_max_mm, v.y_mm);
  }
  return box;
}

}  // namespace

absl::Status BoundaryOptions::Validate() const {
  if (!(vertex_spacing_mm > 0.0) || !std::isfinite(vertex_spacing_mm)) {
    return absl::InvalidArgumentError(
        absl::StrCat("vertex_spacing_mm = ", Num(vertex_spacing_mm),
                     " must be finite and > 0"));
  }
  if (max_cells_per_axis < 8) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_cells_per_axis = ", max_cells_per_axis, " must be at least 8"));
  }
  return margins.Validate();
}

double Polygon::SignedArea() const {
  double twice = 0.0;
  const size_t n = vertices.size();
  for (size_t i = 0; i < n; ++i) {
    const ToolPoint& a = vertices[i];
    const ToolPoint& b = vertices[(i + 1) % n];
    twice += a.x_mm * b.y_mm - b.x_mm * a.y_mm;
  }
  return 0.5 * twice;
}

bool Polygon::Contains(ToolPoint p) const {
  bool inside = false;
  const size_t n = vertices.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const ToolPoint& a = vertices[i];
    const ToolPoint& b = vertices[j];
    if ((a.y_mm > p.y_mm) != (b.y_mm > p.y_mm)) {
      const double x =
          a.x_mm + (p.y_mm - a.y_mm) * (b.x_mm - a.x_mm) / (b.y_mm - a.y_mm);
      if (p.x_mm < x) inside = !inside;
    }
  }
  return inside;
}

absl::StatusOr<WorkspaceBoundary> TraceWorkspaceBoundary(
    const RobotGeometry& g, const BoundaryOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const JointField field(g, options);
  const double jac_norm = MaxJacobianNorm(g, field);
  const JointLimits& lim = g.limits();
  auto cells = [&](double span) {
    const double n =
        std::ceil(span * std::fmax(jac_norm, 1.0) / options.vertex_spacing_mm);
    return static_cast<int>(
        std::clamp(n, 8.0, static_cast<double>(options.max_cells_per_axis)));
  };
  const int n1 = cells(lim.theta1_max_rad - lim.theta1_min_rad);
  const int n4 = cells(lim.theta4_max_rad - lim.theta4_min_rad);
  const std::vector<std::vector<JointQ>> loops =
      Tracer(g, options, n1, n4).Trace();

  std::vector<Polygon> polygons;
  for (const std::vector<JointQ>& loop : loops) {
    Polygon p;
    for (const JointQ& q : loop) {
      absl::StatusOr<Configuration> pose =
          ForwardKinematics(g, JointAngles{q.q1, q.q4});
      if (pose.ok()) p.vertices.push_back(pose->tool);
    }
    if (p.vertices.size() >= 3) polygons.push_back(std::move(p));
  }
  if (polygons.empty()) {
    // The caller's (or the configured) margins are too wide for this
    // geometry: a value out of range, not a missing resource.
    return util::WithErrorInfo(
        absl::OutOfRangeError(absl::StrCat(
            "no valid workspace: the singularity margins (type1_rad = ",
            Num(options.margins.type1_rad),
            ", type2_rad = ", Num(options.margins.type2_rad),
            ") and the configured modes leave no region inside the joint "
            "limits (",
            g.DebugString(), ")")),
        util::kReasonSingularity, "margins");
  }
  auto by_area = [](const Polygon& a, const Polygon& b) {
    return std::fabs(a.SignedArea()) < std::fabs(b.SignedArea());
  };
  std::sort(polygons.begin(), polygons.end(), by_area);
  WorkspaceBoundary out;
  out.outer = std::move(polygons.back());
  polygons.pop_back();
  if (out.outer.SignedArea() < 0.0) {
    std::reverse(out.outer.vertices.begin(), out.outer.vertices.end());
  }
  out.area_mm2 = out.outer.SignedArea();
  for (Polygon& p : polygons) {
    if (!out.outer.Contains(p.vertices.front())) {
      ++out.disconnected_regions;
      continue;
    }
    if (p.SignedArea() > 0.0)
      std::reverse(p.vertices.begin(), p.vertices.end());
    out.area_mm2 += p.SignedArea();
    out.holes.push_back(std::move(p));
  }
  out.bounding_box = BoundingBox(out.outer);
  out.cells_theta1 = n1;
  out.cells_theta4 = n4;
  return out;
}

}  // namespace d2delta::core
