// N controller ticks over the recorded benchmark stream, for instruction counts under
// `valgrind --tool=callgrind`: run with two N and divide the difference of the totals by the
// difference of N, which removes start-up and the recording of the stream.
//   tick_count N [controller 1|2|3] [valveset 1|2]
#include <cstdio>
#include <cstdlib>

#include "stream.hpp"

using namespace clutchctl;

namespace {
volatile double g_sink = 0.0;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: tick_count N [controller 1|2|3|4] [valveset 1|2]\n");
    return 2;
  }
  const long n = std::atol(argv[1]);
  const int ctl = argc > 2 ? std::atoi(argv[2]) : 3;
  const int vs = argc > 3 ? std::atoi(argv[3]) : 1;
  if (n < 0 || ctl < 1 || ctl > 4 || (vs != 1 && vs != 2)) {
    std::fprintf(stderr, "tick_count: N >= 0, controller in 1..4, valveset 1 or 2\n");
    return 2;
  }
  ControllerParams cp = valveset_controller(vs, bench::type_of(ctl));
  bench::bench_env(cp);
  const bench::Stream s = bench::record_stream(cp, vs);
  Controller c(cp);
  double sink = 0.0;
  std::size_t k = 0;
  for (long i = 0; i < n; ++i) {
    if (k == s.size()) {
      k = 0;
      c.reset();
    }
    const ControllerInput in = bench::input_at(s, k);
    const ControllerOutput o = c.step(in);
    sink += bench::sink_of(o);
    ++k;
  }
  g_sink = sink;
  std::printf("%ld ticks, controller %s, valveset %d\n", n, bench::roman(ctl), vs);
  return 0;
}
