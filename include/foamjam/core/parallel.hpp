#pragma once
// Loop helpers over OpenMP. With one thread they run plain serial loops: the
// libgomp of Debian 12 makes a futex system call at every barrier even for a
// team of one (measured: 3 calls per parallel region), which costs more
// than a small step's work. Results do not depend on which path runs: every
// loop body writes only its own index, and reductions here are exact (max,
// or).
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace foamjam {

inline bool one_thread() { return omp_get_max_threads() == 1; }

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
