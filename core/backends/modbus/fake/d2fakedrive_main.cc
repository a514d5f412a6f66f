// d2fakedrive: fake CiA 402 servo drives over Modbus TCP or RTU, for
// running d2deltad's Modbus backend without hardware (deploy/
// modbus-fake.yaml, demos).
//
//   d2fakedrive [--host H] --port P [--drives N] [--unit-id U]
//   d2fakedrive --serial DEV [--baud B] [--drives N] [--unit-id U]
//   common:     [--initial-position-counts C [C ...]]
//               [--word-order high_word_first|low_word_first]
//
// TCP: drive i (0-based) listens on H:P+i with unit id U (with --port 0
// each takes any free port). RTU: all drives share the line DEV, drive i
// answers unit id U+i. One --initial-position-counts value applies to every
// drive, or give one per drive. The register map is the default one
// (docs/backends.md) apart from --word-order.
//
// Prints one line per drive once it serves, "fake drive listening on
// HOST:PORT" (TCP) or "fake drive listening on DEV unit U" (RTU), and runs
// until SIGINT or SIGTERM.

#include <pthread.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "d2delta/modbus/fake_drive.h"

int main(int argc, char** argv) {
  using d2delta::modbus::FakeDrive;
  using d2delta::modbus::FakeDriveOptions;
  using d2delta::modbus::WordOrder;
  CLI::App app{"d2fakedrive: fake CiA 402 servo drives over Modbus TCP/RTU"};
  std::string host = "127.0.0.1";
  int port = -1;
  std::string serial;
  int baud = 115200;
  int drives = 1;
  int unit_id = 1;
  std::vector<int64_t> initial_counts;
  std::string word_order = "high_word_first";
  app.add_option("--host", host, "TCP: address to listen on")
      ->capture_default_str();
  auto* port_opt = app.add_option(
      "--port", port, "TCP: port of the first drive (0: any free port)");
  auto* serial_opt =
      app.add_option("--serial", serial, "RTU: serial device (e.g. a pty)");
  port_opt->excludes(serial_opt);
  app.add_option("--baud", baud, "RTU: baud rate")->capture_default_str();
  app.add_option("--drives", drives, "number of drives")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--unit-id", unit_id,
                 "unit id of the first drive (RTU: then +1 per drive)")
      ->check(CLI::Range(1, 247))
      ->capture_default_str();
  app.add_option("--initial-position-counts", initial_counts,
                 "start position(s) in counts: one, or one per drive");
  app.add_option("--word-order", word_order, "register order of 32-bit values")
      ->check(CLI::IsMember({"high_word_first", "low_word_first"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (port < 0 && serial.empty()) {
    std::fprintf(stderr, "d2fakedrive: give --port or --serial\n");
    return 2;
  }
  if (initial_counts.size() > 1 &&
      initial_counts.size() != static_cast<size_t>(drives)) {
    std::fprintf(stderr,
                 "d2fakedrive: %zu --initial-position-counts values for %d "
                 "drives (give one, or one per drive)\n",
                 initial_counts.size(), drives);
    return 2;
  }
  if (!serial.empty() && unit_id + drives - 1 > 247) {
    std::fprintf(stderr, "d2fakedrive: unit ids %d..%d exceed 247\n", unit_id,
                 unit_id + drives - 1);
    return 2;
  }

  // Block the stop signals in every thread; main waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::vector<FakeDriveOptions> options(static_cast<size_t>(drives));
  for (int i = 0; i < drives; ++i) {
    FakeDriveOptions& o = options[static_cast<size_t>(i)];
    o.registers.word_order = word_order == "low_word_first"
                                 ? WordOrder::kLowWordFirst
                                 : WordOrder::kHighWordFirst;
    if (!initial_counts.empty()) {
      o.initial_position_counts =
          initial_counts[initial_counts.size() == 1 ? 0
                                                    : static_cast<size_t>(i)];
    }
    if (serial.empty()) {
      o.listen_host = host;
      o.port = port == 0 ? 0 : port + i;
      o.unit_id = unit_id;
    } else {
      o.serial_device = serial;
      o.baud = baud;
      o.unit_id = unit_id + i;
    }
  }

  std::vector<std::unique_ptr<FakeDrive>> running;
  if (serial.empty()) {
    for (const FakeDriveOptions& o : options) {
      auto drive = FakeDrive::Start(o);
      if (!drive.ok()) {
        std::fprintf(stderr, "d2fakedrive: %s\n",
                     std::string(drive.status().message()).c_str());
        return 1;
      }
      std::printf("fake drive listening on %s:%d\n", host.c_str(),
                  (*drive)->port());
      running.push_back(std::move(*drive));
    }
  } else {
    auto line = FakeDrive::StartRtuLine(options);
    if (!line.ok()) {
      std::fprintf(stderr, "d2fakedrive: %s\n",
                   std::string(line.status().message()).c_str());
      return 1;
    }
    running = std::move(*line);
    for (const FakeDriveOptions& o : options) {
      std::printf("fake drive listening on %s unit %d\n", serial.c_str(),
                  o.unit_id);
    }
  }
  std::fflush(stdout);

  int sig = 0;
  sigwait(&signals, &sig);
  running.clear();  // Stops the servers.
  return 0;
}
