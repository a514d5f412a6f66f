#include "d2delta/client/workspace_svg.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace d2delta::client {
namespace {

// Maps robot-frame mm to SVG pixels (SVG's y grows downwards).
struct Frame {
  double x0, y1, scale, pad;
  double X(double x_mm) const { return pad + (x_mm - x0) * scale; }
  double Y(double y_mm) const { return pad + (y1 - y_mm) * scale; }
};

std::string Num(double v) { return absl::StrFormat("%.2f", v); }

// Condition number 1 (green) .. 10 and above (red), through yellow.
std::string ConditionColour(double kappa) {
  const double t = std::clamp(std::log(kappa) / std::log(10.0), 0.0, 1.0);
  const int r = static_cast<int>(std::lround(t < 0.5 ? 90 + 330 * t : 255));
  const int g = static_cast<int>(
      std::lround(t < 0.5 ? 200 + 40 * t : 220 - 300 * (t - 0.5)));
  const int b = static_cast<int>(std::lround(120 - 100 * t));
  return absl::StrFormat("#%02x%02x%02x", std::clamp(r, 0, 255),
                         std::clamp(g, 0, 255), std::clamp(b, 0, 255));
}

std::string Line(const Frame& f, double x0, double y0, double x1, double y1,
                 const char* style) {
  return absl::StrCat("<line x1=\"", Num(f.X(x0)), "\" y1=\"", Num(f.Y(y0)),
                      "\" x2=\"", Num(f.X(x1)), "\" y2=\"", Num(f.Y(y1)),
                      "\" style=\"", style, "\"/>\n");
}

std::string Dot(const Frame& f, double x, double y, double r_px,
                const char* style) {
  return absl::StrCat("<circle cx=\"", Num(f.X(x)), "\" cy=\"", Num(f.Y(y)),
                      "\" r=\"", Num(r_px), "\" style=\"", style, "\"/>\n");
}

std::string Text(double x_px, double y_px, const std::string& text,
                 const char* extra = "") {
  return absl::StrCat("<text x=\"", Num(x_px), "\" y=\"", Num(y_px), "\" ",
                      extra, ">", text, "</text>\n");
}

}  // namespace

std::string RenderWorkspaceSvg(const WorkspacePicture& p, double px_per_mm) {
  const v1::Rectangle& box = p.boundary.bounding_box();
  const v1::Geometry& g = p.info.geometry();
  // Frame: the workspace, the base (y = 0) and the arms, with a margin.
  const double x0 = std::min(box.x_min_mm(), -0.5 * g.l5_mm() - g.l1_mm()) - 15;
  const double x1 = std::max(box.x_max_mm(), 0.5 * g.l5_mm() + g.l4_mm()) + 15;
  const double y0 = box.y_min_mm() - 15;
  // Arms may point up as far as L1 / L4 above the base.
  const double y1 = 0.5 * std::max(g.l1_mm(), g.l4_mm()) + 10;
  // The side padding leaves room for the extremes' labels.
  const Frame f{x0, y1, px_per_mm, 90.0};
  const double width = (x1 - x0) * px_per_mm + 2 * f.pad;
  const double height = (y1 - y0) * px_per_mm + f.pad + 80;

  std::string svg = absl::StrCat(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"", Num(width),
      "\" height=\"", Num(height), "\" viewBox=\"0 0 ", Num(width), " ",
      Num(height), "\" font-family=\"sans-serif\" font-size=\"12\">\n",
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      Text(f.pad, 16,
           "D2 workspace: shading = condition number of the tool "
           "Jacobian",
           "font-weight=\"bold\""));

  std::string points;
  for (const v1::ToolPoint& v : p.boundary.outer().vertices()) {
    absl::StrAppend(&points, Num(f.X(v.x_mm())), ",", Num(f.Y(v.y_mm())), " ");
  }
  svg += absl::StrCat("<clipPath id=\"inside\"><polygon points=\"", points,
                      "\"/></clipPath>\n");

  // Cells, clipped to the boundary so the edge is crisp.
  const double cell_px = p.grid.cell_mm() * px_per_mm;
  svg += "<g id=\"cells\" clip-path=\"url(#inside)\">\n";
  for (const v1::GridCell& c : p.grid.cells()) {
    if (!c.reachable() || !c.has_condition_number()) continue;
    svg += absl::StrCat("<rect x=\"", Num(f.X(c.center().x_mm()) - cell_px / 2),
                        "\" y=\"", Num(f.Y(c.center().y_mm()) - cell_px / 2),
                        "\" width=\"", Num(cell_px + 0.5), "\" height=\"",
                        Num(cell_px + 0.5), "\" fill=\"",
                        ConditionColour(c.condition_number()), "\"/>\n");
  }
  svg += "</g>\n";

  // Boundary.
  svg +=
      absl::StrCat("<polygon id=\"boundary\" points=\"", points,
                   "\" style=\"fill:none;stroke:#1f3b73;stroke-width:2\"/>\n");

  // Extremes.
  for (const v1::CornerExtreme& c : p.extremes.corners()) {
    if (!c.assembles()) continue;
    const double x = c.tool().x_mm(), y = c.tool().y_mm();
    svg += Dot(f, x, y, 4, "fill:#1f3b73");
    const double dx = x < -1 ? -10 : (x > 1 ? 10 : 0);
    const char* anchor = x < -1 ? "text-anchor=\"end\""
                                : (x > 1 ? "" : "text-anchor=\"middle\"");
    const double dy = y < box.y_min_mm() + 1 ? 18 : -8;
    svg += Text(f.X(x) + dx, f.Y(y) + dy,
                absl::StrFormat("%s (%.1f, %.1f)", c.name(), x, y), anchor);
  }

  // Base and robot at the pose.
  const double ax = -0.5 * g.l5_mm(), bx = 0.5 * g.l5_mm();
  svg +=
      Line(f, ax, 0, bx, 0, "stroke:#555;stroke-width:6;stroke-linecap:round");
  const v1::Configuration& q = p.pose;
  const char* arm = "stroke:#c0392b;stroke-width:5;stroke-linecap:round";
  const char* link = "stroke:#e67e22;stroke-width:3;stroke-linecap:round";
  svg += Line(f, ax, 0, q.elbow_left().x_mm(), q.elbow_left().y_mm(), arm);
  svg += Line(f, bx, 0, q.elbow_right().x_mm(), q.elbow_right().y_mm(), arm);
  svg += Line(f, q.elbow_left().x_mm(), q.elbow_left().y_mm(),
              q.end_left().x_mm(), q.end_left().y_mm(), link);
  svg += Line(f, q.elbow_right().x_mm(), q.elbow_right().y_mm(),
              q.end_right().x_mm(), q.end_right().y_mm(), link);
  svg += Line(f, q.end_left().x_mm(), q.end_left().y_mm(), q.end_right().x_mm(),
              q.end_right().y_mm(),
              "stroke:#333;stroke-width:4;stroke-linecap:round");
  for (double px : {ax, bx}) svg += Dot(f, px, 0, 5, "fill:#222");
  svg += Dot(f, q.elbow_left().x_mm(), q.elbow_left().y_mm(), 3.5, "fill:#222");
  svg +=
      Dot(f, q.elbow_right().x_mm(), q.elbow_right().y_mm(), 3.5, "fill:#222");
  svg += Dot(f, q.tool().x_mm(), q.tool().y_mm(), 4, "fill:#000");
  svg += Text(f.X(ax) - 8, f.Y(0) - 8, "A", "text-anchor=\"end\"");
  svg += Text(f.X(bx) + 8, f.Y(0) - 8, "B");
  svg += Text(f.X(q.tool().x_mm()), f.Y(q.tool().y_mm()) + 20,
              absl::StrFormat("o (%.1f, %.1f) at theta = (%.3f, %.3f) rad",
                              q.tool().x_mm(), q.tool().y_mm(),
                              q.joints().theta1_rad(), q.joints().theta4_rad()),
              "text-anchor=\"middle\"");

  // Scale bar and legend.
  const double base_y = (y1 - y0) * px_per_mm + f.pad + 30;
  svg +=
      absl::StrCat("<line x1=\"", Num(f.pad), "\" y1=\"", Num(base_y),
                   "\" x2=\"", Num(f.pad + 50 * px_per_mm), "\" y2=\"",
                   Num(base_y), "\" style=\"stroke:#000;stroke-width:2\"/>\n");
  svg += Text(f.pad, base_y + 16, "50 mm");
  const double lx = f.pad + 50 * px_per_mm + 40;
  for (int i = 0; i <= 10; ++i) {
    const double kappa = std::pow(10.0, i / 10.0);
    svg +=
        absl::StrCat("<rect x=\"", Num(lx + i * 18), "\" y=\"",
                     Num(base_y - 10), "\" width=\"18\" height=\"12\" fill=\"",
                     ConditionColour(kappa), "\"/>\n");
  }
  svg += Text(lx, base_y + 16, "condition number 1");
  svg += Text(lx + 11 * 18, base_y + 16, "10+", "text-anchor=\"end\"");
  svg += Text(f.pad, base_y + 36,
              absl::StrFormat("area %.0f mm^2, L1=%.3f L2=%.3f L3=%.3f "
                              "L4=%.3f L5-L6=%.3f mm",
                              p.boundary.area_mm2(), g.l1_mm(), g.l2_mm(),
                              g.l3_mm(), g.l4_mm(), g.l5_mm() - g.l6_mm()));
  svg += "</svg>\n";
  return svg;
}

}  // namespace d2delta::client
