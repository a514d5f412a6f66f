#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/core/path_check.h"
#include "d2delta/core/workspace.h"
#include "d2delta/core/workspace_boundary.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "unary.h"

namespace d2delta::server {
namespace {

v1::Polygon PolygonToProto(const core::Polygon& p) {
  v1::Polygon out;
  for (const core::ToolPoint& v : p.vertices) {
    *out.add_vertices() = server::ToProto(v);
  }
  return out;
}

// The request's margins over the configured defaults (field "margins").
absl::StatusOr<core::SingularityMargins> RequestMargins(
    const ServiceContext& sc, const v1::SingularityMargins& requested) {
  return FromProto(requested, sc.settings->default_margins, "margins");
}

// A non-negative optional size: 0 selects `fallback`.
absl::StatusOr<double> SizeOrDefault(double value, double fallback,
                                     const char* field) {
  if (value == 0.0) return fallback;
  if (!(value > 0.0) || !std::isfinite(value)) {
    return InvalidField(field, absl::StrCat(field, " = ", value,
                                            " must be finite and > 0 "
                                            "(0: default)"));
  }
  return value;
}

// Margins from the request, the core's path check, its result into the
// response: what CheckSegment and CheckArc share.
template <typename Response, typename Check>
absl::Status RunPathCheck(const ServiceContext& sc,
                          const v1::SingularityMargins& requested,
                          Response* response, Check&& check) {
  absl::StatusOr<core::SingularityMargins> margins =
      RequestMargins(sc, requested);
  if (!margins.ok()) return margins.status();
  core::PathCheckOptions options;
  options.margins = *margins;
  absl::StatusOr<core::PathCheckResult> r = check(*sc.geometry->Get(), options);
  if (!r.ok()) return r.status();
  *response->mutable_result() = server::ToProto(*r);
  return absl::OkStatus();
}

}  // namespace

grpc::ServerUnaryReactor* WorkspaceServiceImpl::CheckReachability(
    grpc::CallbackServerContext* ctx,
    const v1::CheckReachabilityRequest* request,
    v1::CheckReachabilityResponse* response) {
  return internal::Unary(
      ctx, sc_, "CheckReachability", *request, response, [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<core::SingularityMargins> margins =
            RequestMargins(sc_, request->margins());
        if (!margins.ok()) return margins.status();
        absl::StatusOr<core::Reachability> r =
            core::CheckReachability(*g, FromProto(request->tool()), *margins);
        if (!r.ok()) return WithFieldPrefix(r.status(), "tool");
        response->set_reachable(r->reachable);
        response->set_failure(server::ToProto(r->failure));
        response->set_excess(r->excess);
        response->set_excess_unit(r->excess_unit);
        response->set_message(r->message);
        response->set_has_solution(r->has_solution);
        if (r->has_solution) {
          *response->mutable_joints() = server::ToProto(r->joints);
          *response->mutable_singularity() = server::ToProto(r->singularity);
        }
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* WorkspaceServiceImpl::GetWorkspaceBoundary(
    grpc::CallbackServerContext* ctx,
    const v1::GetWorkspaceBoundaryRequest* request,
    v1::GetWorkspaceBoundaryResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetWorkspaceBoundary", *request, response,
      [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        core::BoundaryOptions options;
        absl::StatusOr<double> spacing = SizeOrDefault(
            request->vertex_spacing_mm(), 1.0, "vertex_spacing_mm");
        if (!spacing.ok()) return spacing.status();
        // Finer than 0.05 mm would only cost time: the grid is capped anyway.
        if (*spacing < 0.05) {
          return InvalidField("vertex_spacing_mm",
                              absl::StrCat("vertex_spacing_mm = ", *spacing,
                                           " is below the finest supported "
                                           "spacing 0.05 mm"));
        }
        options.vertex_spacing_mm = *spacing;
        options.apply_singularity_margins = !request->ignore_margins();
        absl::StatusOr<core::SingularityMargins> margins =
            RequestMargins(sc_, request->margins());
        if (!margins.ok()) return margins.status();
        options.margins = *margins;
        absl::StatusOr<core::WorkspaceBoundary> b =
            core::TraceWorkspaceBoundary(*g, options);
        if (!b.ok()) return b.status();
        *response->mutable_outer() = PolygonToProto(b->outer);
        for (const core::Polygon& hole : b->holes) {
          *response->add_holes() = PolygonToProto(hole);
        }
        response->set_area_mm2(b->area_mm2);
        *response->mutable_bounding_box() = server::ToProto(b->bounding_box);
        response->set_disconnected_regions(b->disconnected_regions);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* WorkspaceServiceImpl::GetWorkspaceExtremes(
    grpc::CallbackServerContext* ctx,
    const v1::GetWorkspaceExtremesRequest* request,
    v1::GetWorkspaceExtremesResponse* response) {
  return internal::Unary(ctx, sc_, "GetWorkspaceExtremes", *request, response,
                         [&]() -> absl::Status {
                           for (const core::CornerExtreme& c :
                                core::CornerExtremes(*sc_.geometry->Get())) {
                             v1::CornerExtreme* out = response->add_corners();
                             out->set_name(c.name);
                             out->set_description(c.description);
                             *out->mutable_joints() = server::ToProto(c.joints);
                             out->set_assembles(c.assembles);
                             *out->mutable_tool() = server::ToProto(c.tool);
                           }
                           return absl::OkStatus();
                         });
}

grpc::ServerUnaryReactor* WorkspaceServiceImpl::GetInscribedRectangle(
    grpc::CallbackServerContext* ctx,
    const v1::GetInscribedRectangleRequest* request,
    v1::GetInscribedRectangleResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetInscribedRectangle", *request, response,
      [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<double> cell =
            SizeOrDefault(request->cell_mm(), 0.5, "cell_mm");
        if (!cell.ok()) return cell.status();
        core::BoundaryOptions options;
        absl::StatusOr<core::SingularityMargins> margins =
            RequestMargins(sc_, request->margins());
        if (!margins.ok()) return margins.status();
        options.margins = *margins;
        absl::StatusOr<core::WorkspaceBoundary> b =
            core::TraceWorkspaceBoundary(*g, options);
        if (!b.ok()) return b.status();
        absl::StatusOr<core::RectangleMm> r =
            core::LargestInscribedRectangle(*g, *b, options, *cell);
        if (!r.ok()) return r.status();
        *response->mutable_rectangle() = server::ToProto(*r);
        response->set_area_mm2(r->area_mm2());
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* WorkspaceServiceImpl::SampleWorkspaceGrid(
    grpc::CallbackServerContext* ctx,
    const v1::SampleWorkspaceGridRequest* request,
    v1::SampleWorkspaceGridResponse* response) {
  return internal::Unary(
      ctx, sc_, "SampleWorkspaceGrid", *request, response,
      [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<core::SingularityMargins> margins =
            RequestMargins(sc_, request->margins());
        if (!margins.ok()) return margins.status();
        absl::StatusOr<core::WorkspaceGrid> grid = core::SampleWorkspaceGrid(
            *g, FromProto(request->region()), request->cell_mm(), *margins,
            sc_.settings->max_grid_cells);
        if (!grid.ok()) return WithFieldPrefix(grid.status(), "region");
        *response->mutable_region() = server::ToProto(grid->region);
        response->set_cell_mm(grid->cell_mm);
        response->set_columns(grid->columns);
        response->set_rows(grid->rows);
        response->set_reachable_cells(grid->reachable_cells);
        for (const core::GridCell& c : grid->cells) {
          v1::GridCell* out = response->add_cells();
          *out->mutable_center() = server::ToProto(c.center);
          out->set_reachable(c.reachable);
          out->set_failure(server::ToProto(c.failure));
          if (std::isfinite(c.condition_number)) {
            out->set_condition_number(c.condition_number);
          }
          out->set_type1_rad(c.type1_rad);
          out->set_type2_rad(c.type2_rad);
        }
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* WorkspaceServiceImpl::CheckSegment(
    grpc::CallbackServerContext* ctx, const v1::CheckSegmentRequest* request,
    v1::CheckSegmentResponse* response) {
  return internal::Unary(
      ctx, sc_, "CheckSegment", *request, response, [&]() -> absl::Status {
        return RunPathCheck(
            sc_, request->margins(), response,
            [&](const core::RobotGeometry& g, const core::PathCheckOptions& o) {
              return core::CheckSegment(
                  g, {FromProto(request->start()), FromProto(request->end())},
                  o);
            });
      });
}

grpc::ServerUnaryReactor* WorkspaceServiceImpl::CheckArc(
    grpc::CallbackServerContext* ctx, const v1::CheckArcRequest* request,
    v1::CheckArcResponse* response) {
  return internal::Unary(
      ctx, sc_, "CheckArc", *request, response, [&]() -> absl::Status {
        return RunPathCheck(
            sc_, request->margins(), response,
            [&](const core::RobotGeometry& g, const core::PathCheckOptions& o) {
              return core::CheckArc(
                  g,
                  {FromProto(request->center()), request->radius_mm(),
                   request->start_angle_rad(), request->sweep_rad()},
                  o);
            });
      });
}

}  // namespace d2delta::server
