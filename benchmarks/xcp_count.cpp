// N periods of the controller node closing the loop with the plant node (tests/cpp's lockstep
// bench), with or without the XCP slave, for instruction counts under callgrind
// (benchmarks/callgrind_xcp.sh): run with two N and divide the difference of the totals by the
// difference of N; the difference between the modes is what XCP adds per tick.
//   xcp_count N MODE    MODE 0: no slave; 1: slave connected, no DAQ (the signal block only);
//                       2: a DAQ list of tick, x1, p, supply, exhaust at 1 ms (3 ODTs)
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "node/xcp.hpp"
#include "node_helpers.hpp"

using namespace helpers;
using namespace clutchctl::node::xcp;

namespace {

volatile unsigned g_sink = 0;

void command(XcpSlave& s, std::initializer_list<std::uint8_t> c) {
  std::uint8_t b[8] = {};
  std::size_t n = 0;
  for (std::uint8_t v : c) b[n++] = v;
  s.on_frame(kCroId, b, std::uint8_t(n));
  Out out;
  s.service(out);
  if (out.n != 1 || out.frame[0].data[0] != 0xFF) {
    std::fprintf(stderr, "xcp_count: command 0x%02X refused\n", b[0]);
    std::exit(1);
  }
}

void write_daq(XcpSlave& s, const char* name, std::uint8_t size) {
  for (const SignalInfo& g : signals())
    if (std::strcmp(g.name, name) == 0) {
      const std::uint32_t a = g.address;
      command(s, {0xE1, 0xFF, size, 0, std::uint8_t(a), std::uint8_t(a >> 8), std::uint8_t(a >> 16),
                  std::uint8_t(a >> 24)});
    }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: xcp_count N MODE(0|1|2)\n");
    return 2;
  }
  const long n = std::atol(argv[1]);
  const int mode = std::atoi(argv[2]);
  Bench bench(default_config(), plant_config());
  bench.record = false;
  XcpSlave slave(bench.ctrl);
  if (mode >= 1) command(slave, {0xFF, 0});
  if (mode == 2) {  // as tests/cpp/node/test_xcp.cpp sets it up
    command(slave, {0xD5, 0, 1, 0});
    command(slave, {0xD4, 0, 0, 0, 3});
    command(slave, {0xD3, 0, 0, 0, 0, 3});
    command(slave, {0xD3, 0, 0, 0, 1, 1});
    command(slave, {0xD3, 0, 0, 0, 2, 1});
    command(slave, {0xE2, 0, 0, 0, 0, 0});
    write_daq(slave, "x1", 4);
    write_daq(slave, "supply", 1);
    write_daq(slave, "exhaust", 1);
    command(slave, {0xE2, 0, 0, 0, 1, 0});
    write_daq(slave, "p", 4);
    command(slave, {0xE2, 0, 0, 0, 2, 0});
    write_daq(slave, "tick", 4);
    command(slave, {0xE0, 0, 0, 0, 0, 0, 1, 0});
    command(slave, {0xDE, 1, 0, 0});
  }
  Out& out = slave.tx();
  unsigned sink = 0;
  for (long i = 0; i < n; ++i) {
    const double ref = (i / 500) % 2 ? 12e-3 : 4e-3;
    if (mode >= 1) {
      out.clear();
      slave.service(out);
    }
    const ControllerTick t = bench.step(ref);
    if (mode >= 1) {
      out.clear();
      slave.sample(t, out);
      for (int k = 0; k < out.n; ++k) sink += out.frame[std::size_t(k)].data[1];
    }
    sink += t.valve.data[0];
  }
  g_sink = sink;
  std::printf("%ld periods, mode %d, %llu DAQ frames\n", n, mode,
              static_cast<unsigned long long>(slave.stats().daq_frames));
  return 0;
}
