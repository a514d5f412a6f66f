#include "d2delta/server/metrics_endpoint.h"

#include <httplib.h>

#include <chrono>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "listen_address.h"

namespace d2delta::server {

absl::StatusOr<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(
    const std::string& listen_address, std::function<std::string()> render) {
  absl::StatusOr<internal::HostPort> hp =
      internal::ParseListenAddress(listen_address, "metrics.listen_address");
  if (!hp.ok()) return hp.status();
  const std::string& host = hp->host;
  const int port = hp->port;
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
  m->address_ = internal::FormatHostPort(host, bound);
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
