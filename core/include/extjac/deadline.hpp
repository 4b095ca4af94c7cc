// The wall-clock deadline of the call under way, read from the Python side's
// extjac._deadline for each call; the core's long loops honour it.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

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

// Every call into the core holds this lock: the task maps, inverses and augmenters keep
// buffers and Pinocchio data from call to call, so calls from several Python threads
// are serialised (regulate_many's own threads each have their copies).
inline std::mutex &core_mutex() {
  static std::mutex lock;
  return lock;
}

// One call into the core: the lock held, and the caller's deadline (read from Python's
// extjac._deadline with the GIL held) in force for the core's long loops until it returns.
class CallScope {
 public:
  explicit CallScope(double deadline = std::numeric_limits<double>::infinity()) : lock_(core_mutex()) {
    global_deadline().store(deadline, std::memory_order_relaxed);
  }
  ~CallScope() { global_deadline().store(std::numeric_limits<double>::infinity(), std::memory_order_relaxed); }
  CallScope(const CallScope &) = delete;
  CallScope &operator=(const CallScope &) = delete;

 private:
  std::lock_guard<std::mutex> lock_;
};

// The deadline in force for the calling Python code (extjac._deadline.current_deadline();
// the GIL must be held); defined in bindings.cpp.
double python_deadline();

}  // namespace extjac
