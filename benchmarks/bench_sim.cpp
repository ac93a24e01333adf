// Closed-loop simulator speed in C++ alone (no Python): the 9 s benchmark through
// run_closed_loop, repeated; prints simulated seconds per wall second. Then the plant alone:
// Plant::step replaying the valve commands of that run (measure() included, as the loop calls
// it), the cost of one 1 ms period.
//   bench_sim [repeats] [substeps] [valveset] [realistic 0|1]
// Also the binary profiled with callgrind (docs/PERFORMANCE.md, "Where the time goes").
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "benchmark_sequence.hpp"
#include "sim/closed_loop.hpp"

using namespace clutchctl;

namespace {
using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }
// This thread's CPU time [s]: on a shared machine the wall time also counts time descheduled.
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
// "median M ms (min m ms)" of the sorted copy of v, in milliseconds.
void print_ms(const char* what, std::vector<double> v) {
  std::sort(v.begin(), v.end());
  std::printf("%s median %.3f ms (min %.3f ms)", what, v[v.size() / 2] * 1e3, v.front() * 1e3);
}
}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 50;
  const int substeps = argc > 2 ? std::atoi(argv[2]) : 4;
  const int vs = argc > 3 ? std::atoi(argv[3]) : 1;
  const bool realistic = argc > 4 && std::atoi(argv[4]) != 0;
  if (repeats < 1 || (vs != 1 && vs != 2)) {
    std::fprintf(stderr, "usage: bench_sim [repeats >= 1] [substeps] [valveset 1|2] [realistic 0|1]\n");
    return 2;
  }
  const std::vector<double> ref = bench::reference(2);
  const ControllerParams cp = valveset_controller(vs);
  PlantParams pp = valveset_plant(vs, realistic);
  pp.substeps = substeps;
  std::vector<double> wall(static_cast<std::size_t>(repeats)), cpu(wall.size());
  double check = 0.0;
  std::vector<ValveCommand> cmds;
  std::vector<double> x1_loop;
  for (std::size_t r = 0; r < wall.size(); ++r) {
    const double c = cpu_now();
    const auto a = Clock::now();
    const RunLog L = run_closed_loop(cp, pp, ref.data(), ref.size());
    wall[r] = seconds(a);
    cpu[r] = cpu_now() - c;
    check += L.x1.back();
    if (cmds.empty()) {
      x1_loop = L.x1;
      for (std::size_t k = 0; k < L.w.size(); ++k) cmds.push_back(ValveCommand{L.supply_cmd[k] != 0, L.exhaust_cmd[k] != 0});
    }
  }
  std::sort(wall.begin(), wall.end());
  const double sim_s = double(ref.size()) * pp.period, med = wall[wall.size() / 2];
  std::printf("valveset %d, realistic %d, substeps %d: 9 s run median %.3f ms (min %.3f ms) "
              "over %d runs = %.0f x real time (x1 end %.6f mm)\n",
              vs, int(realistic), substeps, med * 1e3, wall.front() * 1e3, repeats, sim_s / med,
              check / repeats * 1e3);
  print_ms("  CPU time per run:", cpu);
  std::printf("\n");

  // The plant alone on the same commands: the closed loop's trajectory (checked, untimed).
  bool same = true;
  {
    Plant p(pp);
    for (std::size_t k = 0; k < cmds.size(); ++k) {
      same = same && p.state()(0) == x1_loop[k];
      p.measure();
      p.step(cmds[k]);
    }
  }
  std::vector<double> plant(static_cast<std::size_t>(repeats)), plant_cpu(plant.size());
  double sink = 0.0;
  for (std::size_t r = 0; r < plant.size(); ++r) {
    Plant p(pp);
    const double c0 = cpu_now();
    const auto a = Clock::now();
    for (const ValveCommand c : cmds) {
      sink += p.measure().x1;
      p.step(c);
    }
    plant[r] = seconds(a);
    plant_cpu[r] = cpu_now() - c0;
  }
  std::sort(plant_cpu.begin(), plant_cpu.end());
  std::sort(plant.begin(), plant.end());
  const double per = 1e9 / double(cmds.size());
  std::printf("plant alone (measure + step, the run's commands; trajectory %s): median %.1f ns "
              "(min %.1f ns) per period = %.0f x real time (sum %.3g)\n  CPU time per period: median %.1f ns "
              "(min %.1f ns)\n",
              same ? "identical" : "DIFFERS", plant[plant.size() / 2] * per, plant.front() * per,
              sim_s / plant[plant.size() / 2], sink, plant_cpu[plant_cpu.size() / 2] * per, plant_cpu.front() * per);
  return same ? 0 : 1;
}
