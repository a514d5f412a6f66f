#include "d2delta/server/metrics_endpoint.h"

#include <httplib.h>

#include <chrono>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace d2delta::server {

absl::StatusOr<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(
    const std::string& listen_address, std::function<std::string()> render) {
  const size_t colon = listen_address.rfind(':');
  int port = -1;
  if (colon == std::string::npos ||
      !absl::SimpleAtoi(listen_address.substr(colon + 1), &port) || port < 0 ||
      port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics.listen_address \"", listen_address,
                     "\" must be host:port (port 0: any free)"));
  }
  std::string host = listen_address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[') {
    host = host.substr(1, host.size() - 2);
  }
  std::unique_ptr<MetricsEndpoint> m(new MetricsEndpoint());
  m->http_ = std::make_unique<httplib::Server>();
  // Two threads are plenty for a scraper or two (the default is eight).
  m->http_->new_task_queue = [] { return new httplib::ThreadPool(2); };
  m->http_->Get("/metrics", [render = std::move(render)](
                                const httplib::Request&, httplib::Response& r) {
    r.set_content(render(), "text/plain; version=0.0.4; charset=utf-8");
  });
  const int bound = port == 0
                        ? m->http_->bind_to_any_port(host)
                        : (m->http_->bind_to_port(host, port) ? port : -1);
  if (bound <= 0) {
    return absl::UnavailableError(
        absl::StrCat("metrics: cannot listen on ", listen_address,
                     " (address in use, or not a local address?)"));
  }
  m->address_ = absl::StrCat(
      host.find(':') != std::string::npos ? absl::StrCat("[", host, "]") : host,
      ":", bound);
  m->thread_ =
      std::thread([http = m->http_.get()] { http->listen_after_bind(); });
  // stop() only stops a server that is running: wait until it is, so that
  // destroying a just-started endpoint cannot hang.
  for (int i = 0; i < 5000 && !m->http_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return m;
}

MetricsEndpoint::~MetricsEndpoint() {
  if (http_ != nullptr) http_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace d2delta::server
