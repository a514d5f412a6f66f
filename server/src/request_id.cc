#include "request_id.h"

#include <memory>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "d2delta/util/sha256.h"
#include "reactors.h"

namespace d2delta::server::internal {
namespace {

constexpr size_t kMaxRequestIdLength = 128;

int64_t NowUnixNs() { return absl::ToUnixNanos(absl::Now()); }

}  // namespace

RequestIdCall::RequestIdCall(const grpc::CallbackServerContext* ctx,
                             const ServiceContext& sc, const char* method,
                             const google::protobuf::Message& request,
                             google::protobuf::Message* response,
                             bool persisted)
    : sc_(sc), response_(response) {
  const google::protobuf::FieldDescriptor* field =
      request.GetDescriptor()->FindFieldByName("request_id");
  if (field == nullptr || sc.request_ids == nullptr) return;
  const std::string id = request.GetReflection()->GetString(request, field);
  if (id.empty()) return;
  if (id.size() > kMaxRequestIdLength) {
    answer_ =
        util::Error(absl::InvalidArgumentError(absl::StrCat(
                        "request_id has ", id.size(), " characters, at most ",
                        kMaxRequestIdLength, " (a UUID has 36)")),
                    util::kReasonInvalidValue,
                    {{util::kMetaValue, absl::StrCat(id.size())},
                     {util::kMetaLimit, absl::StrCat(kMaxRequestIdLength)}},
                    "request_id");
    return;
  }
  // Whose: the token's name, or without authentication the client's
  // address (a retry comes on a new connection, from another port).
  absl::StatusOr<Caller> caller = Authorize(ctx, sc, method);
  const std::string who =
      caller.ok()
          ? ClientKey(*caller, internal::PeerOf(ctx), sc.access->enabled())
          : internal::PeerOf(ctx);
  // What: the request without its id.
  std::unique_ptr<google::protobuf::Message> bare(request.New());
  bare->CopyFrom(request);
  bare->GetReflection()->ClearField(bare.get(), field);
  std::string bytes;
  bare->SerializePartialToString(&bytes);
  const std::string fingerprint = util::Sha256Hex(bytes);
  const std::string key = RequestIds::Key(who, method, id);
  std::string first;
  switch (
      sc.request_ids->Begin(key, fingerprint, persisted, NowUnixNs(), &first)) {
    case RequestIds::Found::kNew:
      key_ = key;
      return;
    case RequestIds::Found::kDone:
      if (!response_->ParseFromString(first)) {
        answer_ = absl::InternalError("a remembered answer does not parse");
      } else {
        answer_ = absl::OkStatus();
        sc.log->Info("retry", absl::StrCat("method=", method, " request_id=\"",
                                           id, "\" answered as before"));
      }
      return;
    case RequestIds::Found::kPending:
      answer_ = util::Error(absl::AbortedError(absl::StrCat(
                                "the first ", method, " with request_id \"", id,
                                "\" has not finished yet: retry shortly")),
                            util::kReasonRequestInProgress,
                            {{util::kMetaValue, id}}, "request_id");
      return;
    case RequestIds::Found::kMismatch:
      answer_ = util::Error(
          absl::InvalidArgumentError(
              absl::StrCat("request_id \"", id, "\" came before with another ",
                           method, " request: use a new id for a new request")),
          util::kReasonRequestIdReused, {{util::kMetaValue, id}}, "request_id");
      return;
  }
}

RequestIdCall::~RequestIdCall() {
  if (!key_.empty()) sc_.request_ids->Forget(key_);
}

void RequestIdCall::Done(const absl::Status& status) {
  if (key_.empty()) return;
  const std::string key = std::move(key_);
  key_.clear();  // done: the destructor leaves it
  if (!status.ok()) {
    sc_.request_ids->Forget(key);
    return;
  }
  if (absl::Status s =
          sc_.request_ids->Finish(key, response_->SerializeAsString());
      !s.ok()) {
    sc_.log->Error("retry", s.message());
  }
}

}  // namespace d2delta::server::internal
