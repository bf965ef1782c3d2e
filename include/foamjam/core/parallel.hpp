#pragma once
// Loop helpers over OpenMP. With one thread they run plain serial loops: the
// libgomp of Debian 12 makes a futex system call at every barrier even for a
// team of one (measured: 3 calls per parallel region), which costs more
// than a small step's work. Results do not depend on which path runs: every
// loop body writes only its own index, and reductions here are exact (max,
// or).
#include <omp.h>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define FOAMJAM_PAUSE() _mm_pause()
#else
#define FOAMJAM_PAUSE() ((void)0)
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <thread>
#include <utility>
#include <vector>

namespace foamjam {

inline bool one_thread() { return omp_get_max_threads() == 1; }

// A barrier for the threads of one parallel region that spins on one
// shared counter: cheaper than libgomp's barrier (docs/determinism.md has
// the timings). A step runs in one parallel region with a few of these
// barriers between its phases (Team below). It spins only while the team
// fits the processors, and yields after a while; with more threads than
// processors it yields at once, since a spinning thread would keep the one
// it waits for off the processor. It yields rather than sleeping on a
// futex, which is far slower when another process shares the cores.
class SpinBarrier {
 public:
  explicit SpinBarrier(int spin_limit = 20000) : spin_limit_(spin_limit) {}
  void wait(int n) {
    if (n <= 1) return;
    const unsigned gen = gen_.load(std::memory_order_acquire);
    if (count_.fetch_add(1, std::memory_order_acq_rel) == n - 1) {
      count_.store(0, std::memory_order_relaxed);
      gen_.store(gen + 1, std::memory_order_release);
      return;
    }
    for (int spins = 0; gen_.load(std::memory_order_acquire) == gen; ++spins) {
      if (spins < spin_limit_) FOAMJAM_PAUSE();
      else std::this_thread::yield();
    }
  }

 private:
  alignas(64) std::atomic<int> count_{0};
  alignas(64) std::atomic<unsigned> gen_{0};
  int spin_limit_;
};

// One thread's view of a team running a step's phases in one parallel
// region: its number t of n, a barrier between phases, and its share of a
// loop. With one thread (n = 1) the phases run serially and sync() is
// free. The partition of a loop never decides a result: every loop body
// writes only its own index, and cross-thread results (Top2, flags) are
// combined exactly.
// A thread's busy time in team steps (seconds spent in phases, waits at
// the barriers excluded), one cache line each: the load balance of
// NeighbourList::owned is fed from it.
struct alignas(64) BusySlot { double seconds = 0; };
inline double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Team {
  int t = 0, n = 1;
  SpinBarrier* bar = nullptr;
  BusySlot* busy = nullptr;  // this thread's busy time, when measured
  mutable double since = 0;  // start of the current phase (with busy)
  void sync() const {
    if (n <= 1) return;
    if (!busy) { bar->wait(n); return; }
    busy->seconds += wall_seconds() - since;
    bar->wait(n);
    since = wall_seconds();
  }
  // A barrier that leaves the busy slot alone (its wait is not counted
  // either): between a sync() and this, every thread's slot holds its
  // final value, so one thread may read them all (NeighbourList::rebalance).
  void sync_quiet() const {
    if (n <= 1) return;
    bar->wait(n);
    if (busy) since = wall_seconds();
  }
  std::pair<std::size_t, std::size_t> range(std::size_t len) const {
    return {len * std::size_t(t) / std::size_t(n), len * std::size_t(t + 1) / std::size_t(n)};
  }
};

// Threads a step would use: 1 when one_thread(), else the OpenMP maximum.
inline int team_threads() { return one_thread() ? 1 : omp_get_max_threads(); }

// Runs f(Team&) on every thread of one parallel region (serially with one
// thread, without any OpenMP construct). With busy (team_threads() slots),
// each thread adds its time in phases to its slot.
template <class F>
void team_run(F&& f, BusySlot* busy = nullptr) {
  const int nt = team_threads();
  if (nt == 1) {
    Team tm;
    f(tm);
    return;
  }
  SpinBarrier bar(nt <= omp_get_num_procs() ? 20000 : 0);
#pragma omp parallel num_threads(nt)
  {
    Team tm{omp_get_thread_num(), omp_get_num_threads(), &bar, busy ? busy + omp_get_thread_num() : nullptr};
    if (tm.busy) tm.since = wall_seconds();
    f(tm);
    if (tm.busy) tm.busy->seconds += wall_seconds() - tm.since;
  }
}

template <class F>
void parallel_for(std::size_t n, F&& f) {
  if (one_thread()) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) f(i);
}

// Max of f(i) over i (exact in any order).
template <class F>
double parallel_max(std::size_t n, F&& f) {
  double m = 0;
  if (one_thread()) {
    for (std::size_t i = 0; i < n; ++i) m = std::max(m, f(i));
    return m;
  }
#pragma omp parallel for schedule(static) reduction(max : m)
  for (std::size_t i = 0; i < n; ++i) m = std::max(m, f(i));
  return m;
}

// The two largest values of f(i) (f >= 0): {largest, second largest}. The
// pair is a property of the set of values, so any combination order gives
// the same result.
struct Top2 {
  double a = 0, b = 0;
  void add(double v) {
    if (v > a) { b = a; a = v; }
    else if (v > b) b = v;
  }
};
template <class F>
Top2 parallel_top2(std::size_t n, F&& f) {
  Top2 t;
  if (one_thread()) {
    for (std::size_t i = 0; i < n; ++i) t.add(f(i));
    return t;
  }
  const int nt = omp_get_max_threads();
  std::vector<Top2> part(static_cast<std::size_t>(nt));
#pragma omp parallel num_threads(nt)
  {
    Top2 mine;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) mine.add(f(i));
    part[static_cast<std::size_t>(omp_get_thread_num())] = mine;
  }
  for (const Top2& p : part) { t.add(p.a); t.add(p.b); }
  return t;
}

// Runs f(i), which returns a flag; true if any flag was set.
template <class F>
bool parallel_any(std::size_t n, F&& f) {
  int any = 0;
  if (one_thread()) {
    for (std::size_t i = 0; i < n; ++i) any |= f(i) ? 1 : 0;
    return any != 0;
  }
#pragma omp parallel for schedule(static) reduction(| : any)
  for (std::size_t i = 0; i < n; ++i) any |= f(i) ? 1 : 0;
  return any != 0;
}

}  // namespace foamjam
