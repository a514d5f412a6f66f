#include <google/protobuf/util/time_util.h>

#include "absl/time/time.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "unary.h"
#include "version.h"

namespace d2delta::server {

grpc::ServerUnaryReactor* RobotServiceImpl::GetRobotInfo(
    grpc::CallbackServerContext* ctx, const v1::GetRobotInfoRequest* request,
    v1::GetRobotInfoResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetRobotInfo", *request, response,
      [&](const Caller& caller) -> absl::Status {
        *response->mutable_geometry() = ToProto(sc_.geometry->Get()->spec());
        *response->mutable_nominal_geometry() =
            ToProto(sc_.settings->nominal_geometry.spec());
        response->set_geometry_source(sc_.geometry->source());
        *response->mutable_default_margins() =
            ToProto(sc_.settings->default_margins);
        response->set_backend(sc_.settings->backend);
        v1::BuildInfo* build = response->mutable_build();
        build->set_version(kVersion);
        build->set_git_commit(kGitCommit);
        build->set_build_type(kBuildType);
        build->set_compiler(kCompiler);
        *response->mutable_start_time() =
            google::protobuf::util::TimeUtil::NanosecondsToTimestamp(
                absl::ToUnixNanos(sc_.start_time));
        response->set_max_batch_points(sc_.settings->max_batch_points);
        if (sc_.motion != nullptr) {
          response->set_realtime(sc_.motion->controller().realtime());
          response->set_realtime_scheduler(
              sc_.motion->controller().realtime_report());
        }
        response->set_caller_name(caller.name);
        // Role and v1::Role share their numbering (observer 1 ... admin 3).
        response->set_caller_role(static_cast<v1::Role>(caller.role));
        response->set_authentication_enabled(sc_.access->enabled());
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
