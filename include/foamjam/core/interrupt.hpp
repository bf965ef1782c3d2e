#pragma once
// SIGINT / SIGTERM: set a flag that long loops check, so a run, an unjam
// search, a ramp or a sweep stops cleanly at the next poll (within about a
// second: each loop polls at a granularity chosen for that, docs/faults.md)
// and keeps what it finished.
#include <atomic>

namespace foamjam {

std::atomic<bool>& interrupt_flag();
inline bool interrupted() { return interrupt_flag().load(std::memory_order_relaxed); }
// The signals received so far: a loop that runs after a first interrupt on
// purpose (a sweep merging its finished jobs) stops at the next one.
int interrupt_count();
void install_interrupt_handlers();  // SIGINT and SIGTERM set the flag

// A wall-time limit for the job the calling thread runs (a sweep's
// job_time_limit): the loops that poll interrupted() also poll
// job_deadline_passed() on the same thread and stop the job as failed with
// the reason "timeout". Per thread, so concurrent jobs have their own.
void set_job_deadline(double seconds);  // from now; <= 0 clears it
bool job_deadline_passed();
double job_time_limit();  // the limit set on this thread (0: none)

}  // namespace foamjam
