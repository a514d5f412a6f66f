#ifndef D2DELTA_SERVER_RUNTIME_NAMES_H_
#define D2DELTA_SERVER_RUNTIME_NAMES_H_

/// @file
/// The application layer's names as the adapters use them: the server is a
/// thin gRPC layer over d2delta::runtime (docs/dev/design.md, "Layers"), and
/// these using-declarations keep its code and tests reading
/// `MotionRuntime`, `ServerSettings`, `ToProto` without a prefix.

#include "d2delta/runtime/audit_log.h"
#include "d2delta/runtime/calibration_jobs.h"
#include "d2delta/runtime/cell_store.h"
#include "d2delta/runtime/config.h"
#include "d2delta/runtime/convert.h"
#include "d2delta/runtime/geometry_store.h"
#include "d2delta/runtime/geometry_versions.h"
#include "d2delta/runtime/log.h"
#include "d2delta/runtime/motion_config.h"
#include "d2delta/runtime/motion_runtime.h"
#include "d2delta/runtime/request_ids.h"
#include "d2delta/runtime/ticker.h"

namespace d2delta::server {

using runtime::Answer;
using runtime::AuditEntry;
using runtime::AuditLog;
using runtime::BackendConfigFor;
using runtime::BackendRegistration;
using runtime::CalibrationJobInfo;
using runtime::CalibrationJobResult;
using runtime::CalibrationJobs;
using runtime::CalibrationJobsOptions;
using runtime::CalibrationJobState;
using runtime::CellData;
using runtime::CellStore;
using runtime::ConfigOverrides;
using runtime::FromProto;
using runtime::GeometryStore;
using runtime::GeometryVersion;
using runtime::GeometryVersions;
using runtime::HandOver;
using runtime::IsLoopbackAddress;
using runtime::JogRequest;
using runtime::JogSessionEntry;
using runtime::JogSessions;
using runtime::KinematicsSelfTest;
using runtime::kStateGeometryFile;
using runtime::LoadConfigFile;
using runtime::Logger;
using runtime::LogLevel;
using runtime::MergeGeometry;
using runtime::MergeLimits;
using runtime::MotionEntry;
using runtime::MotionRuntime;
using runtime::MotionSettings;
using runtime::MoveSpec;
using runtime::ParseConfigYaml;
using runtime::ParseLogLevel;
using runtime::RequestIds;
using runtime::ResolveSettings;
using runtime::ServerSettings;
using runtime::StartRequest;
using runtime::StatusAnswer;
using runtime::TaughtPointRecord;
using runtime::TlsSettings;
using runtime::ToProto;
using runtime::ToString;

namespace internal {
using runtime::internal::Ticker;
}  // namespace internal

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_RUNTIME_NAMES_H_
