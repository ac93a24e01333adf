// Controller::step timing: ns per tick (median, p99, max) for controllers I, II, III, IV over the
// recorded 9 s benchmark stream, plus a count of heap allocations during the timed ticks.
//
// Two timings per controller:
//  * per tick: steady_clock::now() before and after every step. Each sample includes one timer
//    read (measured here as the median of back-to-back now() pairs and printed), so p99 and max
//    are honest upper bounds of the tick plus the timer.
//  * per pass: one now() pair around a whole 9000-tick pass; pass time / 9000 is the mean tick
//    cost with the timer overhead amortised to nothing.
// Run pinned to one core:  taskset -c 1 ./bench_tick [passes]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "stream.hpp"

#include "alloc_counter.hpp"

using namespace clutchctl;
using Clock = std::chrono::steady_clock;

namespace {
std::int64_t ns(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
}

double quantile(std::vector<std::int64_t>& v, double q) {
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return double(v[k]);
}

volatile double g_sink = 0.0;  // keeps the ticks' results alive
}  // namespace

int main(int argc, char** argv) {
  const int passes = argc > 1 ? std::atoi(argv[1]) : 200;
  if (passes < 1) {
    std::fprintf(stderr, "usage: bench_tick [passes >= 1]\n");
    return 2;
  }

  // Timer overhead: back-to-back reads.
  std::vector<std::int64_t> tim(200000);
  for (auto& d : tim) {
    const auto a = Clock::now();
    d = ns(a, Clock::now());
  }
  std::printf("timer: steady_clock::now() back-to-back median %.0f ns, p99 %.0f ns\n",
              quantile(tim, 0.5), quantile(tim, 0.99));
  std::printf("%-3s %-3s %8s %8s %8s %10s %8s %10s %8s\n", "vs", "ctl", "median", "p99", "p99.9",
              "max", ">2us", "pass_mean", "allocs");

  for (int vs : {1, 2})
    for (int ctl : {1, 2, 3, 4}) {
      ControllerParams cp = valveset_controller(vs, bench::type_of(ctl));
      bench::bench_env(cp);
      const bench::Stream s = bench::record_stream(cp, vs);
      const std::size_t n = s.size();
      std::vector<std::int64_t> tick(n * std::size_t(passes));
      std::vector<std::int64_t> pass(static_cast<std::size_t>(passes));
      Controller c(cp);
      double sink = 0.0;
      const long allocs_before = alloc_counter::count();
      for (int r = 0; r < passes; ++r) {  // per-tick timing
        c.reset();
        for (std::size_t k = 0; k < n; ++k) {
          const ControllerInput in = bench::input_at(s, k);
          const auto a = Clock::now();
          const ControllerOutput o = c.step(in);
          const auto b = Clock::now();
          tick[std::size_t(r) * n + k] = ns(a, b);
          sink += bench::sink_of(o);
        }
      }
      for (int r = 0; r < passes; ++r) {  // per-pass timing
        c.reset();
        const auto a = Clock::now();
        for (std::size_t k = 0; k < n; ++k) {
          const ControllerInput in = bench::input_at(s, k);
          const ControllerOutput o = c.step(in);
          sink += bench::sink_of(o);
        }
        pass[std::size_t(r)] = ns(a, Clock::now());
      }
      const long allocs = alloc_counter::count() - allocs_before;
      g_sink = sink;
      const double pass_mean = quantile(pass, 0.5) / double(n);
      const auto over_2us = std::count_if(tick.begin(), tick.end(), [](std::int64_t d) { return d > 2000; });
      std::printf("%-3d %-3s %8.0f %8.0f %8.0f %10.0f %8ld %10.1f %8ld\n", vs, bench::roman(ctl),
                  quantile(tick, 0.5), quantile(tick, 0.99), quantile(tick, 0.999),
                  double(*std::max_element(tick.begin(), tick.end())), long(over_2us), pass_mean,
                  allocs);
    }
  std::printf("ticks per row: %d passes x 9000; times in ns; pass_mean = median pass / 9000 "
              "(no per-tick timer); >2us = ticks over 2 us; allocs = operator new calls during all timed ticks\n",
              passes);
  return 0;
}
