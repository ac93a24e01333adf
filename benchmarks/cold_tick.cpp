// The controller tick after a 1 ms sleep ("cold") against back-to-back ticks ("hot"), with
// the loop's warm-up option (rt.warm_us, runtime/loop.hpp) off and on: clutchd's period
// (drain, node tick, send) over the in-process SimPort (valveset 1, controller III, realistic
// plant), timed with CLOCK_MONOTONIC around the node tick and around the whole period.
//
//   cold_tick [periods] [warm_us] [cpu] [priority]
//
// Modes, each `periods` long, in one process: hot (no sleep), cold (absolute 1 ms deadlines,
// as run_periods), warm (the same deadlines with the loop's WarmUp of warm_us before each:
// the rehearsal on a shadow node, then a spin). Node time advances one period per period in
// every mode, so each does the same work. Prints p50 / p99 / p99.9 / max of the node tick and
// of the whole period (drain with the plant's step, tick, send) per mode. docs/PERFORMANCE.md.
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "runtime/loop.hpp"
#include "runtime/rt.hpp"
#include "runtime/sim_port.hpp"

using namespace clutchctl;
using namespace clutchctl::node;
using namespace clutchctl::runtime;

namespace {

// The port's clock: node time advanced by exactly one period per period in every mode, so that
// each mode does the same work (a fresh sample every tick); only the sleep differs.
std::int64_t g_sim_ns = 0;
std::int64_t sim_clock() noexcept { return g_sim_ns; }

struct Sample {
  std::int64_t tick_ns, period_ns;
};

// One controller_period with timing points around the node tick (the same calls, in order).
Sample timed_period(ControllerNode& node, SimPort& port, LoopStats& st, std::int64_t now) {
  const std::int64_t t0 = rt::now_ns();
  node.on_timing(0, 0);
  if (drain(node, port, st, now)) node.on_rx_backlog();
  const std::int64_t a = rt::now_ns();
  const ControllerTick t = node.tick(now);
  const std::int64_t b = rt::now_ns();
  node.on_bus_event(send(port, t.valve, st) == can::TxStatus::Ok ? BusEvent::TxOk : BusEvent::TxFailed);
  if (t.has_status) send(port, t.status, st);
  if (t.has_load) send(port, t.load, st);
  const std::int64_t c = rt::now_ns();
  return {b - a, c - t0};
}

double pct(std::vector<std::int64_t> v, double q) {
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, std::size_t(q * double(v.size())));
  return double(v[i]);
}

void report(const char* mode, const std::vector<Sample>& s) {
  std::vector<std::int64_t> tick, period;
  for (const Sample& x : s) {
    tick.push_back(x.tick_ns);
    period.push_back(x.period_ns);
  }
  std::printf("%-5s tick   p50 %6.0f  p99 %6.0f  p99.9 %6.0f  max %7.0f ns\n", mode, pct(tick, 0.5),
              pct(tick, 0.99), pct(tick, 0.999), pct(tick, 1.0));
  std::printf("%-5s period p50 %6.0f  p99 %6.0f  p99.9 %6.0f  max %7.0f ns\n", mode, pct(period, 0.5),
              pct(period, 0.99), pct(period, 0.999), pct(period, 1.0));
}

// warm_ns < 0: no sleep (hot); 0: sleep to each deadline (cold); > 0: the loop's WarmUp.
std::vector<Sample> run(int periods, std::int64_t warm_ns) {
  ControllerNodeConfig cfg;
  ControllerNode node(cfg);
  SimPortConfig sc = sim_port_config(cfg, 1);
  sc.clock = &sim_clock;
  SimPort port(sc);
  g_sim_ns = 0;
  LoopStats st;
  WarmUp warm(node, warm_ns);
  std::vector<Sample> out;
  out.reserve(std::size_t(periods));
  rt::Deadline dl(1000000);
  dl.start();
  for (int k = 0; k < periods + 200; ++k) {
    if (warm_ns >= 0) {
      warm.before(dl, node, g_sim_ns + 1000000);
      dl.wait();
    }
    g_sim_ns += 1000000;
    const Sample s = timed_period(node, port, st, g_sim_ns);
    if (k >= 200) out.push_back(s);  // the first 200: start-up (safe state until samples arrive)
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int periods = argc > 1 ? std::atoi(argv[1]) : 5000;
  const std::int64_t warm_ns = (argc > 2 ? std::atoll(argv[2]) : 50) * 1000;
  const int cpu = argc > 3 ? std::atoi(argv[3]) : -1;
  const int prio = argc > 4 ? std::atoi(argv[4]) : 0;
  if (periods < 1 || warm_ns < 0) {
    std::fprintf(stderr, "usage: cold_tick [periods >= 1] [warm_us >= 0] [cpu] [priority]\n");
    return 2;
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) std::perror("sched_setaffinity");
  }
  rt::RtRequest req;
  req.lock_memory = true;
  req.priority = prio;
  req.cpu_dma_latency_us = 0;
  for (const std::string& w : rt::setup_realtime(req)) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("sizeof ControllerNode %zu, SimPort %zu\n", sizeof(ControllerNode), sizeof(SimPort));
  std::printf("%d periods per mode, warm-up %lld us\n", periods, static_cast<long long>(warm_ns / 1000));
  report("hot", run(periods, -1));
  report("cold", run(periods, 0));
  report("warm", run(periods, warm_ns));
  return 0;
}
