#ifndef D2DELTA_SERVER_SRC_REACTORS_H_
#define D2DELTA_SERVER_SRC_REACTORS_H_

// Internal: what every handler shares besides unary.h. Authorize() is the
// call's access check (docs/security.md): unary handlers reach it through
// internal::Unary, streaming ones call it first and answer a denial with a
// Refused reactor.

#include <grpcpp/grpcpp.h>

#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/server/access.h"
#include "d2delta/server/service_context.h"
#include "d2delta/server/status_mapping.h"

namespace d2delta::server::internal {

/// The caller of this call, or why it may not call `method` of the
/// service `sc` serves.
inline absl::StatusOr<Caller> Authorize(const grpc::CallbackServerContext* ctx,
                                        const ServiceContext& sc,
                                        absl::string_view method) {
  std::vector<absl::string_view> values;
  const auto range = ctx->client_metadata().equal_range("authorization");
  for (auto it = range.first; it != range.second; ++it) {
    values.emplace_back(it->second.data(), it->second.size());
  }
  return sc.access->Authorize(sc.service, method, values, ctx->peer());
}

/// A streaming call refused before it starts (denied, or a bad request):
/// finishes at once with `status`. Base is the call's reactor type
/// (grpc::ServerWriteReactor<Response>, ServerReadReactor<Request>,
/// ServerBidiReactor<Request, Response>).
template <typename Base>
class Refused final : public Base {
 public:
  explicit Refused(const absl::Status& status) {
    this->Finish(ToGrpcStatus(status));
  }
  void OnDone() override { delete this; }
};

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_REACTORS_H_
