#include "foamjam/core/interrupt.hpp"

#include <chrono>
#include <csignal>

namespace foamjam {

std::atomic<bool>& interrupt_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

namespace {
// Lock-free atomics are safe to touch in a signal handler.
std::atomic<int> g_signals{0};
extern "C" void on_signal(int) {
  g_signals.fetch_add(1, std::memory_order_relaxed);
  interrupt_flag().store(true);
}
}  // namespace

int interrupt_count() { return g_signals.load(std::memory_order_relaxed); }

void install_interrupt_handlers() {
  interrupt_flag();  // construct before any signal can arrive
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

namespace {
using Clock = std::chrono::steady_clock;
thread_local Clock::time_point t_deadline{};
thread_local double t_limit = 0;
}  // namespace

void set_job_deadline(double seconds) {
  t_limit = seconds > 0 ? seconds : 0;
  if (t_limit > 0)
    t_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}
bool job_deadline_passed() { return t_limit > 0 && Clock::now() > t_deadline; }
double job_time_limit() { return t_limit; }

}  // namespace foamjam
