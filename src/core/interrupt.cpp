#include "foamjam/core/interrupt.hpp"

#include <csignal>

namespace foamjam {

std::atomic<bool>& interrupt_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

namespace {
extern "C" void on_signal(int) { interrupt_flag().store(true); }
}  // namespace

void install_interrupt_handlers() {
  interrupt_flag();  // construct before any signal can arrive
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

}  // namespace foamjam
