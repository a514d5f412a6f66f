#include "d2delta/runtime/audit_log.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace d2delta::runtime {
namespace {

using ::testing::HasSubstr;

std::string Dir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Fixed width, so that every line has the same length.
std::string Num(int i) {
  std::string n = std::to_string(i);
  return std::string(6 - n.size(), '0') + n;
}

AuditEntry Entry(int i) {
  AuditEntry e;
  e.time = absl::FromUnixSeconds(1'800'000'000) + absl::Milliseconds(i);
  e.caller = "plc";
  e.peer = "ipv4:127.0.0.1:40000";
  e.method = "d2delta.v1.MotionService/MoveLinear";
  e.request = "lease_id: \"L\" n: " + Num(i);
  return e;
}

TEST(AuditLogTest, FormatIsOneJsonObjectWithEverythingEscaped) {
  AuditEntry e = Entry(0);
  e.code = absl::StatusCode::kPermissionDenied;
  e.message = "needs \"operator\"\nnext line\\";
  const std::string line = AuditLog::Format(e);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_THAT(line, HasSubstr("\"time\":\"2027-01-15T08:00:00.000000Z\""));
  EXPECT_THAT(line, HasSubstr("\"caller\":\"plc\""));
  EXPECT_THAT(line, HasSubstr("\"code\":\"PERMISSION_DENIED\""));
  EXPECT_THAT(line,
              HasSubstr(R"("message":"needs \"operator\"\nnext line\\")"));
  EXPECT_THAT(line, HasSubstr(R"("request":"lease_id: \"L\" n: 000000")"));
  EXPECT_EQ(line.front(), '{');
  EXPECT_EQ(line.back(), '}');
}

TEST(AuditLogTest, AppendsAndRotatesKeepingTheNewestFiles) {
  const std::string dir = Dir("d2delta_audit_test");
  AuditLog::Options o;
  o.path = dir + "/audit.log";
  o.max_file_bytes = 4096;
  o.files_kept = 3;
  const size_t line_bytes = AuditLog::Format(Entry(0)).size() + 1;
  const int per_file =
      static_cast<int>((o.max_file_bytes + line_bytes - 1) / line_bytes);
  const int total = per_file * 6 + 2;  // more than 1 + files_kept files
  {
    absl::StatusOr<std::unique_ptr<AuditLog>> log = AuditLog::Open(o);
    ASSERT_TRUE(log.ok()) << log.status();
    for (int i = 0; i < total; ++i) ASSERT_TRUE((*log)->Record(Entry(i)).ok());
    EXPECT_EQ((*log)->lines_written(), total);
    EXPECT_EQ((*log)->write_errors(), 0);
  }
  // The current file holds the last 2 lines; .1 .. .3 the files before it,
  // newest first; older ones are gone.
  std::vector<std::string> current = Lines(o.path);
  ASSERT_EQ(current.size(), 2u);
  EXPECT_THAT(current.back(), HasSubstr("n: " + Num(total - 1)));
  int next = total - 2;
  for (int k = 1; k <= 3; ++k) {
    std::vector<std::string> lines = Lines(o.path + "." + std::to_string(k));
    ASSERT_EQ(lines.size(), static_cast<size_t>(per_file)) << k;
    EXPECT_THAT(lines.back(), HasSubstr("n: " + Num(next - 1)));
    next -= per_file;
  }
  EXPECT_FALSE(std::filesystem::exists(o.path + ".4"));
  // Reopening appends.
  absl::StatusOr<std::unique_ptr<AuditLog>> again = AuditLog::Open(o);
  ASSERT_TRUE(again.ok());
  ASSERT_TRUE((*again)->Record(Entry(999)).ok());
  EXPECT_EQ(Lines(o.path).size(), 3u);
}

TEST(AuditLogTest, OptionsAreValidated) {
  AuditLog::Options o;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));  // no path
  o.path = "/tmp/x";
  o.max_file_bytes = 10;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("audit.max_file_bytes = 10 must be >= 4096"));
  o.max_file_bytes = 4096;
  o.files_kept = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("audit.files_kept = 0"));
  o.files_kept = 1;
  EXPECT_TRUE(o.IsValid(&why));
  o.path = "/nonexistent-dir/audit.log";
  EXPECT_EQ(AuditLog::Open(o).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace d2delta::runtime
