// The controller node's cost per 1 ms period with and without SecOC (docs/PERFORMANCE.md,
// "SecOC"): the plant node and the controller node in lockstep over the Fig. 2 benchmark
// sequence (controller III, valveset 1); timed is only what clutchd's loop does with the node
// each period: on_frame for every frame received (sensor, every 10th period the reference; with
// SecOC each followed by its authentication frame) and tick (which signs the valve command).
//   bench_secoc time [runs]    median ns per period over `runs` runs of 9000 periods, each mode
//   bench_secoc count N 0|1    N periods without / with SecOC, for callgrind's instruction count
//                              (benchmarks/callgrind_secoc.sh)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "benchmark_sequence.hpp"
#include "can/secoc_openssl.hpp"
#include "node/controller_node.hpp"
#include "node/plant_node.hpp"

using namespace clutchctl;
using namespace clutchctl::node;
using Clock = std::chrono::steady_clock;

namespace {
constexpr std::int64_t kMs = 1000000;
const can::secoc::Key kKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                              0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};

struct Loop {
  can::secoc::CmacAes128 mac{kKey};
  std::unique_ptr<ControllerNode> ctrl;
  std::unique_ptr<PlantNode> plant;
  can::secoc::Sender tcu_fv{1};
  std::uint8_t tcu_counter = 0;
  std::int64_t now = 0;
  bool secure;

  explicit Loop(bool s) : secure(s) {
    ControllerNodeConfig cc;
    cc.controller = valveset_controller(1);
    PlantNodeConfig pc;
    pc.plant = valveset_plant(1, false);
    ctrl = s ? std::make_unique<ControllerNode>(cc, mac, 1, 0) : std::make_unique<ControllerNode>(cc);
    plant = s ? std::make_unique<PlantNode>(pc, mac, 1, 0) : std::make_unique<PlantNode>(pc);
  }
  // One period; returns the ns spent in the controller node (0 when not timed).
  std::int64_t period(double ref, bool timed) {
    TxFrame rx[4];
    int n = 0;
    rx[n++] = plant->tick(now, now == 0 ? 0 : 1);
    if (secure) plant->take_auth(rx[n++]);
    if ((now / kMs) % 10 == 0) {
      TxFrame& r = rx[n++];
      r.id = can::kReferenceId;
      can::encode(can::ReferenceFrame{ref, true, can::TypeCode::Unspecified, tcu_counter}, r.data);
      tcu_counter = can::next_counter(tcu_counter);
      if (secure) {
        TxFrame& a = rx[n++];
        a.id = can::secoc::kReferenceAuthId;
        tcu_fv.sign(mac, can::kReferenceDataId, r.data, r.dlc, a.data);
      }
    }
    const auto t0 = timed ? Clock::now() : Clock::time_point{};
    for (int i = 0; i < n; ++i) ctrl->on_frame(rx[i].id, rx[i].data, rx[i].dlc, now);
    const ControllerTick t = ctrl->tick(now);
    const std::int64_t spent =
        timed ? std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count() : 0;
    plant->on_frame(t.valve.id, t.valve.data, t.valve.dlc, now);
    if (t.has_valve_auth) plant->on_frame(t.valve_auth.id, t.valve_auth.data, t.valve_auth.dlc, now);
    now += kMs;
    return spent;
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "time";
  const std::vector<double> ref = bench::reference(2);  // 9000 periods
  if (mode == "count") {
    if (argc < 4) {
      std::fprintf(stderr, "usage: bench_secoc count N 0|1\n");
      return 2;
    }
    const long n = std::atol(argv[2]);
    Loop l(std::atoi(argv[3]) != 0);
    for (long k = 0; k < n; ++k) l.period(ref[std::size_t(k) % ref.size()], false);
    std::printf("%ld periods, trips %llu, x1 %.6f mm\n", n, (unsigned long long)l.ctrl->stats().trips,
                l.plant->plant().state()(0) * 1e3);
    return 0;
  }
  const int runs = argc > 2 ? std::atoi(argv[2]) : 11;
  if (mode != "time" || runs < 1) {
    std::fprintf(stderr, "usage: bench_secoc time [runs >= 1] | bench_secoc count N 0|1\n");
    return 2;
  }
  std::printf("%-9s %10s %10s %10s %10s   (ns per period in the controller node; %d runs of %zu periods)\n",
              "mode", "median", "p99", "max", "run_mean", runs, ref.size());
  double base = 0;
  for (int secure = 0; secure <= 1; ++secure) {
    std::vector<double> med, p99, mx, mean;
    for (int r = 0; r < runs; ++r) {
      Loop l(secure != 0);
      std::vector<double> t(ref.size());
      for (std::size_t k = 0; k < ref.size(); ++k) t[k] = double(l.period(ref[k], true));
      double sum = 0;
      for (double x : t) sum += x;
      mean.push_back(sum / double(t.size()));
      std::sort(t.begin(), t.end());
      med.push_back(t[t.size() / 2]);
      p99.push_back(t[t.size() * 99 / 100]);
      mx.push_back(t.back());
      if (l.ctrl->stats().trips != 0 || l.ctrl->stats().sensor_rejected != 0) {
        std::fprintf(stderr, "bench_secoc: the loop tripped or rejected a frame\n");
        return 1;
      }
    }
    std::printf("%-9s %10.0f %10.0f %10.0f %10.1f\n", secure ? "SecOC" : "plain", median(med), median(p99),
                median(mx), median(mean));
    if (secure) std::printf("SecOC adds %.0f ns per period (median of the run medians)\n", median(med) - base);
    else base = median(med);
  }
  return 0;
}
