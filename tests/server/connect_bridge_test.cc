// The HTTP bridge's server streams (server/src/http/connect_bridge.h)
// against a real server: a reader that stops reading pauses the stream
// after a bounded read-ahead and resumes it, and closing a stream, paused or
// not, always ends its call (a hold left behind would block OnDone, and so
// the HTTP thread and SIGTERM, forever). The hang guard is ctest's timeout.

#include "http/connect_bridge.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "d2delta/server/server.h"
#include "d2delta/v1/motion_service.pb.h"

namespace d2delta::server::http {
namespace {

class ConnectBridgeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir =
        (std::filesystem::temp_directory_path() / "d2delta-bridge-test")
            .string();
    server_ = Server::Start(settings, &log_).value();
    access_ = std::make_unique<Authorizer>(
        MethodRoles::ForAllServices().value(), nullptr);
    bridge_ = std::make_unique<ConnectBridge>(
        grpc::CreateChannel(server_->address(),
                            grpc::InsecureChannelCredentials()),
        access_.get(), nullptr);
  }

  // StreamState every millisecond: the read-ahead fills in a few ms.
  std::shared_ptr<ConnectStream> OpenFastStateStream() {
    v1::StreamStateRequest r;
    r.mutable_interval()->set_nanos(1'000'000);
    CallRequest call;
    call.path = "/d2delta.v1.MotionService/StreamState";
    call.message = r.SerializeAsString();
    call.peer = "http:ipv4:127.0.0.1:1";
    return bridge_->OpenStream(call);
  }

  static uint64_t CycleOf(const std::string& message) {
    v1::StreamStateResponse r;
    EXPECT_TRUE(r.ParseFromString(message));
    return r.state().cycle();
  }

  Logger log_{LogLevel::kError};
  std::unique_ptr<Server> server_;
  std::unique_ptr<Authorizer> access_;
  std::unique_ptr<ConnectBridge> bridge_;
};

TEST_F(ConnectBridgeTest, AReaderThatFallsBehindPausesTheStreamAndResumesIt) {
  std::shared_ptr<ConnectStream> s = OpenFastStateStream();
  std::string m;
  ASSERT_EQ(s->Next(std::chrono::seconds(10), &m),
            ConnectStream::Event::kMessage);
  uint64_t last = CycleOf(m);
  // Not read for a while: the bridge holds at most kQueued, gRPC's flow
  // control the rest (its window), so what waits is bounded, in order.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  size_t waiting = 0;
  while (s->Next(std::chrono::milliseconds(0), &m) ==
             ConnectStream::Event::kMessage &&
         waiting < 100000) {
    ++waiting;
    const uint64_t cycle = CycleOf(m);
    EXPECT_GE(cycle, last);  // a state may repeat (1 kHz both sides)
    last = cycle;
  }
  EXPECT_GT(waiting, 0u);
  EXPECT_LT(waiting, 100000u);
  // Reading resumed: newer states keep coming.
  const uint64_t before = last;
  for (int i = 0; i < 50; ++i) {
    ASSERT_EQ(s->Next(std::chrono::seconds(10), &m),
              ConnectStream::Event::kMessage);
    const uint64_t cycle = CycleOf(m);
    EXPECT_GE(cycle, last);
    last = cycle;
  }
  EXPECT_GT(last, before);
  s->Close();
  EXPECT_EQ(s->status().error_code(), grpc::StatusCode::CANCELLED);
}

TEST_F(ConnectBridgeTest, ClosingAlwaysEndsTheCallPausedOrNot) {
  // Closed at many moments: while paused, while a read completes, just
  // after a resume. Each Close must return (its call's OnDone ran).
  for (int i = 0; i < 40; ++i) {
    std::shared_ptr<ConnectStream> s = OpenFastStateStream();
    std::string m;
    ASSERT_EQ(s->Next(std::chrono::seconds(10), &m),
              ConnectStream::Event::kMessage);
    std::this_thread::sleep_for(std::chrono::milliseconds(i % 16));
    if (i % 3 == 0) (void)s->Next(std::chrono::milliseconds(0), &m);
    s->Close();
    // Ended: what was queued, then the end; never idle.
    ConnectStream::Event e;
    do {
      e = s->Next(std::chrono::milliseconds(0), &m);
    } while (e == ConnectStream::Event::kMessage);
    EXPECT_EQ(e, ConnectStream::Event::kEnd);
  }
}

TEST_F(ConnectBridgeTest, CancelAllEndsStreamsAndRefusesNewCalls) {
  std::shared_ptr<ConnectStream> s = OpenFastStateStream();
  std::string m;
  ASSERT_EQ(s->Next(std::chrono::seconds(10), &m),
            ConnectStream::Event::kMessage);
  bridge_->CancelStreams();
  // The queue drains, then the end: cancelled.
  ConnectStream::Event e;
  do {
    e = s->Next(std::chrono::seconds(10), &m);
  } while (e == ConnectStream::Event::kMessage);
  EXPECT_EQ(e, ConnectStream::Event::kEnd);
  EXPECT_EQ(s->status().error_code(), grpc::StatusCode::CANCELLED);
  CallRequest call;
  call.path = "/d2delta.v1.RobotService/GetRobotInfo";
  call.peer = "http:ipv4:127.0.0.1:1";
  EXPECT_EQ(bridge_->Unary(call).status.error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

}  // namespace
}  // namespace d2delta::server::http
