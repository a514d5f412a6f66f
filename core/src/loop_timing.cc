#include "d2delta/core/loop_timing.h"

#include <algorithm>

namespace d2delta::core {

void LatenessHistogram::Record(int64_t late_ns, int64_t period_ns) {
  late_ns = std::max<int64_t>(0, late_ns);
  const size_t bin =
      static_cast<size_t>(std::min<int64_t>(late_ns / 1000, kBins));
  bins_[bin].fetch_add(1, std::memory_order_relaxed);
  cycles_.fetch_add(1, std::memory_order_relaxed);
  if (late_ns > period_ns) late_.fetch_add(1, std::memory_order_relaxed);
  if (late_ns > max_ns_.load(std::memory_order_relaxed)) {
    max_ns_.store(late_ns, std::memory_order_relaxed);
  }
}

LoopTiming LatenessHistogram::Summary() const {
  LoopTiming t;
  t.cycles = cycles_.load();
  t.late_cycles = late_.load();
  t.max_lateness_us = static_cast<double>(max_ns_.load()) * 1e-3;
  uint64_t total = 0;
  for (const auto& b : bins_) total += b.load();
  if (total == 0) return t;
  uint64_t seen = 0;
  bool have50 = false;
  for (size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i].load();
    if (!have50 && seen * 2 >= total) {
      t.p50_lateness_us = static_cast<double>(i);
      have50 = true;
    }
    if (seen * 100 >= total * 99) {
      t.p99_lateness_us = static_cast<double>(i);
      break;
    }
  }
  return t;
}

}  // namespace d2delta::core
