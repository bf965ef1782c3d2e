#pragma once
// SIGINT / SIGTERM: set a flag that long loops check, so a sweep stops
// cleanly between (or inside) jobs and keeps every finished job.
#include <atomic>

namespace foamjam {

std::atomic<bool>& interrupt_flag();
inline bool interrupted() { return interrupt_flag().load(std::memory_order_relaxed); }
void install_interrupt_handlers();  // SIGINT and SIGTERM set the flag

}  // namespace foamjam
