// The wall-clock deadline of the call under way, shared with the Python side: its
// extjac._deadline.deadline() sets it, the core's long loops honour it.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

namespace extjac {

// Seconds of CLOCK_MONOTONIC, the clock of Python's time.monotonic on Linux.
inline double monotonic_seconds() {
  using namespace std::chrono;
  return duration_cast<duration<double>>(steady_clock::now().time_since_epoch()).count();
}

// The instant (monotonic seconds) after which long loops give up; inf: none.
inline std::atomic<double> &global_deadline() {
  static std::atomic<double> instant{std::numeric_limits<double>::infinity()};
  return instant;
}

inline bool past_global_deadline() {
  const double instant = global_deadline().load(std::memory_order_relaxed);
  return std::isfinite(instant) && monotonic_seconds() > instant;
}

}  // namespace extjac
