// Memory of a real d2deltad process: resident size when idle, and its growth
// over many calls (targets in docs/dev/performance.md).
//
//   build/bin/bench_rpc_memory [--calls N] [--threads T]
//
// Starts build/bin/d2deltad (next to this binary) on a free port, reads
// VmRSS from /proc, warms up with 20k calls (allocator caches settle), then
// runs N mixed calls (default 1e6) from T client threads and reads VmRSS again.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "d2delta/client/client.h"

namespace {

long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      long kb = 0;
      in >> kb;
      return kb;
    }
    std::getline(in, key);
  }
  return -1;
}

void Run(const std::string& target, long calls, int threads) {
  std::atomic<long> next{0}, errors{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      d2delta::client::ClientOptions options;
      options.target = target;
      d2delta::client::Client c(options);
      for (long i; (i = next++) < calls;) {
        const double x = -60.0 + static_cast<double>(i % 120);
        absl::Status s =
            (i % 2) ? c.Ik(x, -150).status()
                    : c.Fk(0.001 * static_cast<double>(i % 500), 0.3).status();
        if (!s.ok()) ++errors;
      }
    });
  }
  for (auto& t : pool) t.join();
  if (errors) std::fprintf(stderr, "%ld calls failed\n", errors.load());
}

}  // namespace

int main(int argc, char** argv) {
  long calls = 1000000;
  int threads = 4;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--calls") calls = std::atol(argv[i + 1]);
    if (flag == "--threads") threads = std::atoi(argv[i + 1]);
  }
  std::string self(argv[0]);
  const std::string server = self.substr(0, self.rfind('/') + 1) + "d2deltad";
  int out[2];
  if (pipe(out) != 0) return 1;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    execl(server.c_str(), server.c_str(), "--listen", "127.0.0.1:0",
          "--state-dir", "/tmp/d2delta-memory-state", "--log-level", "warning",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  FILE* in = fdopen(out[0], "r");
  char line[256] = {};
  if (std::fgets(line, sizeof line, in) == nullptr) return 1;
  std::string target(line);
  target = target.substr(target.rfind(' ') + 1);
  target.erase(target.find_last_not_of("\n") + 1);

  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long idle = RssKb(pid);
  Run(target, 20000, threads);
  const long warm = RssKb(pid);
  const auto start = std::chrono::steady_clock::now();
  Run(target, calls, threads);
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  const long after = RssKb(pid);
  kill(pid, SIGTERM);
  waitpid(pid, nullptr, 0);
  std::printf(
      "idle_rss_mb %.1f\nwarm_rss_mb %.1f\nafter_rss_mb %.1f\n"
      "growth_percent %.2f\ncalls %ld\nseconds %.1f\n",
      static_cast<double>(idle) / 1024.0, static_cast<double>(warm) / 1024.0,
      static_cast<double>(after) / 1024.0,
      100.0 * static_cast<double>(after - warm) / static_cast<double>(warm),
      calls, s);
  return 0;
}
