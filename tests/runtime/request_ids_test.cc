#include "d2delta/runtime/request_ids.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace d2delta::runtime {
namespace {

using Found = RequestIds::Found;

constexpr int64_t kMinuteNs = 60'000'000'000;

std::string TempPath(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("request_ids_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TEST(RequestIdsTest, ARetryGetsTheFirstAnswerAndAnotherRequestIsRefused) {
  RequestIds ids({});
  const std::string key = RequestIds::Key("alice", "MoveLinear", "r1");
  std::string answer;
  EXPECT_EQ(ids.Begin(key, "fp", false, 0, &answer), Found::kNew);
  // While the first call runs.
  EXPECT_EQ(ids.Begin(key, "fp", false, 1, &answer), Found::kPending);
  ASSERT_TRUE(ids.Finish(key, "motion 7").ok());
  EXPECT_EQ(ids.Begin(key, "fp", false, 2, &answer), Found::kDone);
  EXPECT_EQ(answer, "motion 7");
  EXPECT_EQ(ids.Begin(key, "other", false, 3, &answer), Found::kMismatch);
  // Another caller, or another method, with the same id is another call.
  EXPECT_EQ(ids.Begin(RequestIds::Key("bob", "MoveLinear", "r1"), "fp", false,
                      4, &answer),
            Found::kNew);
  EXPECT_EQ(ids.Begin(RequestIds::Key("alice", "MoveArc", "r1"), "fp", false, 5,
                      &answer),
            Found::kNew);
}

TEST(RequestIdsTest, AFailedCallIsForgottenAndOldAnswersExpire) {
  RequestIds::Options o;
  o.window_ns = 10 * kMinuteNs;
  o.capacity = 3;
  RequestIds ids(o);
  std::string answer;
  const std::string key = RequestIds::Key("alice", "MoveLinear", "r1");
  ASSERT_EQ(ids.Begin(key, "fp", false, 0, &answer), Found::kNew);
  ids.Forget(key);  // it failed: the retry runs it
  ASSERT_EQ(ids.Begin(key, "fp", false, 1, &answer), Found::kNew);
  ASSERT_TRUE(ids.Finish(key, "ok").ok());
  EXPECT_EQ(ids.Begin(key, "fp", false, 10 * kMinuteNs, &answer), Found::kDone);
  // Past the window: a new call.
  EXPECT_EQ(ids.Begin(key, "fp", false, 10 * kMinuteNs + 2, &answer),
            Found::kNew);
  // A full table drops its oldest, never refuses.
  for (int i = 0; i < 5; ++i) {
    const std::string k = RequestIds::Key("c", "M", std::to_string(i));
    ASSERT_EQ(ids.Begin(k, "fp", false, 20 * kMinuteNs + i, &answer),
              Found::kNew);
    ASSERT_TRUE(ids.Finish(k, "x").ok());
  }
  EXPECT_LE(ids.size(), 3u);
}

// A full table drops the oldest finished move first, then persisted
// answers, and never a call still running (its retry would run it twice).
TEST(RequestIdsTest, AFullTableKeepsRunningCallsAndPersistedAnswersLongest) {
  RequestIds::Options o;
  o.capacity = 3;
  RequestIds ids(o);
  std::string answer;
  const std::string running = RequestIds::Key("a", "MoveLinear", "running");
  const std::string applied = RequestIds::Key("a", "ApplyCalibration", "v");
  ASSERT_EQ(ids.Begin(running, "fp", false, 0, &answer), Found::kNew);
  ASSERT_EQ(ids.Begin(applied, "fp", true, 1, &answer), Found::kNew);
  ASSERT_TRUE(ids.Finish(applied, "v1").ok());
  for (int i = 0; i < 5; ++i) {
    const std::string k = RequestIds::Key("a", "MoveLinear", std::to_string(i));
    ASSERT_EQ(ids.Begin(k, "fp", false, 10 + i, &answer), Found::kNew);
    ASSERT_TRUE(ids.Finish(k, "m").ok());
  }
  EXPECT_EQ(ids.size(), 3u);
  EXPECT_EQ(ids.Begin(running, "fp", false, 20, &answer), Found::kPending);
  EXPECT_EQ(ids.Begin(applied, "fp", true, 20, &answer), Found::kDone);
  EXPECT_EQ(answer, "v1");
}

TEST(RequestIdsTest, PersistedAnswersSurviveARestartOthersDoNot) {
  const std::string path = TempPath("ids.txt");
  std::filesystem::remove(path);
  RequestIds::Options o;
  o.path = path;
  {
    RequestIds ids(o);
    ASSERT_TRUE(ids.Load(0).ok());  // no file yet: none
    std::string answer;
    const std::string point =
        RequestIds::Key("alice", "CreateTaughtPoint", "tab\tand\nnewline");
    ASSERT_EQ(ids.Begin(point, "fp1", true, 100, &answer), Found::kNew);
    ASSERT_TRUE(ids.Finish(point, std::string("binary\0\xff", 8)).ok());
    const std::string move = RequestIds::Key("alice", "MoveLinear", "m");
    ASSERT_EQ(ids.Begin(move, "fp2", false, 100, &answer), Found::kNew);
    ASSERT_TRUE(ids.Finish(move, "motion").ok());
  }
  RequestIds again(o);
  ASSERT_TRUE(again.Load(200).ok());
  std::string answer;
  EXPECT_EQ(again.Begin(RequestIds::Key("alice", "CreateTaughtPoint",
                                        "tab\tand\nnewline"),
                        "fp1", true, 300, &answer),
            Found::kDone);
  EXPECT_EQ(answer, std::string("binary\0\xff", 8));
  EXPECT_EQ(again.Begin(RequestIds::Key("alice", "MoveLinear", "m"), "fp2",
                        false, 300, &answer),
            Found::kNew);
  // Past the persisted window (24 h) at load: gone.
  RequestIds late(o);
  ASSERT_TRUE(late.Load(100 + o.persisted_window_ns + 1).ok());
  EXPECT_EQ(late.size(), 0u);
  // A damaged file stops the start rather than forgetting silently.
  std::ofstream(path) << "something else\n";
  RequestIds damaged(o);
  EXPECT_EQ(damaged.Load(0).code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace d2delta::runtime
