// Memory bandwidth of this machine at 1 and 2 threads, for reading the
// engine's numbers at large N: a triad c = a + s b over three 256 MB
// arrays (24 bytes an element counted; the write-allocate read of c is
// not) and a read of two, best of 5 each. Prints GB/s.
// Usage: bandwidth
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

int main() {
  const std::size_t n = std::size_t(1) << 25;  // 32 Mi doubles, 256 MB an array
  std::vector<double> a(n, 1.0), b(n, 2.0), c(n, 0.0);
  const int most = std::min(2, omp_get_num_procs());
  for (int nt = 1; nt <= most; ++nt) {
    double triad = 1e300, read = 1e300, sink = 0;
    for (int rep = 0; rep < 5; ++rep) {
      auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for num_threads(nt) schedule(static)
      for (std::size_t i = 0; i < n; ++i) c[i] = a[i] + 1.5 * b[i];
      triad = std::min(triad, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      double sum = 0;
      t0 = std::chrono::steady_clock::now();
#pragma omp parallel for num_threads(nt) schedule(static) reduction(+ : sum)
      for (std::size_t i = 0; i < n; ++i) sum += a[i] + b[i];
      read = std::min(read, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      sink += sum + c[rep];
    }
    std::printf("threads %d: triad %.1f GB/s, read %.1f GB/s%s\n", nt, 24.0 * double(n) / triad / 1e9,
                16.0 * double(n) / read / 1e9, sink < 0 ? " " : "");
  }
  return 0;
}
