// The in-process ports of clutchd (--can sim / --can null): frames flow both ways through the
// loop's own period function, the controller leaves its safe state and tracks the benchmark
// steps on the simulated actuator, missed deadlines are caught up, nothing allocates.
#include <cmath>
#include <csignal>

#include "alloc_counter.hpp"
#include "benchmark_sequence.hpp"
#include "check.hpp"
#include "node_helpers.hpp"
#include "runtime/loop.hpp"
#include "runtime/sim_port.hpp"

using namespace clutchctl::runtime;
using namespace helpers;

namespace {

std::int64_t g_fake_ns = 0;  // the port's clock in these tests
std::int64_t fake_clock() noexcept { return g_fake_ns; }

SimPortConfig fake_clock_config(const ControllerNodeConfig& c, int valveset, bool realistic = true) {
  SimPortConfig sc = sim_port_config(c, valveset, 1, realistic);
  sc.clock = &fake_clock;
  return sc;
}

// One controller period at time k ms on both clocks (the loop's and the port's).
ControllerTick period(ControllerNode& n, SimPort& p, LoopStats& st, std::int64_t k) {
  g_fake_ns = k * kMs;
  return controller_period(n, p, st, k * kMs, 0, 0);
}

}  // namespace

TEST_CASE("the sequence is the benchmark's (tests/cpp/benchmark_sequence.hpp)") {
  CHECK(sizeof kSimSequence / sizeof kSimSequence[0] == sizeof bench::kFig2 / sizeof bench::kFig2[0]);
  for (std::size_t i = 0; i < sizeof bench::kFig2 / sizeof bench::kFig2[0]; ++i) {
    CHECK(kSimSequence[i].t_end == bench::kFig2[i].t_end);
    CHECK(kSimSequence[i].ref == bench::kFig2[i].ref);
  }
  const std::vector<double> r = bench::reference(2);
  int differ = 0;
  for (std::size_t k = 0; k < r.size(); ++k) differ += sim_reference(double(k) * 1e-3) != r[k];
  CHECK(differ == 0);
}

TEST_CASE("the ring keeps order and drops when full") {
  FrameRing<4> ring;
  for (std::uint32_t i = 0; i < 5; ++i) {
    TxFrame t;
    t.id = 0x100 + i;
    t.data[3] = std::uint8_t(i);
    CHECK(ring.push(t) == (i < 4));
  }
  CHECK(ring.dropped() == 1);
  can::RxFrame f;
  for (std::uint32_t i = 0; i < 4; ++i) {
    CHECK(ring.pop(f));
    CHECK(f.id == 0x100 + i);
    CHECK(f.data[3] == i);
    CHECK(!f.error && !f.extended && f.dlc == 8);
  }
  CHECK(!ring.pop(f));
}

TEST_CASE("sim: frames both ways every period; the controller leaves the safe state and tracks") {
  // What clutchd --can sim runs (realistic plant), and the paper plant. Tracking is checked
  // where docs/REPRODUCTION.md has every dwell end inside the dead band: valveset 1 realistic
  // and both paper plants. Valveset 2 realistic has a documented 1.3 mm limit cycle in the
  // second 16 mm dwell, so there only the frame flow and the safe state are checked.
  struct Case { int vs; bool realistic, check_tracking; };
  for (const Case cs : {Case{1, true, true}, Case{2, true, false}, Case{1, false, true}, Case{2, false, true}}) {
    const ControllerNodeConfig c = default_config(cs.vs);
    ControllerNode node(c);
    SimPort port(fake_clock_config(c, cs.vs, cs.realistic));
    LoopStats st;
    ControllerTick t;
    double worst_end_err = 0;
    int supply_ticks = 0, exhaust_ticks = 0;
    const std::int64_t n = 9000;  // the 4.5 s sequence twice
    for (std::int64_t k = 0; k < n; ++k) {
      t = period(node, port, st, k);
      supply_ticks += t.cmd.supply;
      exhaust_ticks += t.cmd.exhaust;
      // End of each dwell after the first step: within the dead band (0.4 mm), as the lockstep
      // test of the nodes asks (test_controller_node.cpp).
      if ((k + 1) % 500 == 0 && k % 4500 > 600) {
        const double e = std::fabs(port.plant().plant().state()(0) - sim_reference(double(k) * 1e-3));
        if (e > worst_end_err) worst_end_err = e;
      }
    }
    const SimStats& s = port.stats();
    // Every period: one valve command to the plant, one sensor frame back, decoded and accepted.
    CHECK(s.valve_frames == std::uint64_t(n));
    CHECK(s.sensor_frames == std::uint64_t(n));
    CHECK(s.reference_frames == std::uint64_t(n / 10));
    CHECK(s.status_frames == std::uint64_t(n / 10));
    CHECK(s.plant_steps == std::uint64_t(n - 1));  // the first sample is the initial state
    CHECK(s.catch_up_steps == 0);
    CHECK(s.rx_dropped == 0);
    CHECK(node.stats().sensor_accepted == std::uint64_t(n));
    CHECK(node.stats().sensor_rejected == 0);
    CHECK(node.stats().reference_accepted == std::uint64_t(n / 10));
    CHECK(st.rx_rejected == 0);
    CHECK(port.pending() == 0);
    // Safe only at startup: a sample arrives every tick from the first, and the tick with the
    // recovery_frames-th good one acts, so recovery_frames - 1 ticks are safe; no trip later.
    CHECK(node.stats().safe_ticks == std::uint64_t(c.recovery_frames - 1));
    CHECK(node.stats().trips == 0);
    CHECK(node.stats().recoveries == 1);
    CHECK(!t.safe);
    CHECK(supply_ticks > 0);
    CHECK(exhaust_ticks > 0);
    CHECK(s.tracked == std::uint64_t(n - 1));
    CHECK(s.max_abs_err <= 16e-3 + 1e-9);  // never further off than the largest reference step
    if (cs.check_tracking) CHECK(worst_end_err < 0.4e-3);
  }
}

TEST_CASE("null port: nothing arrives, so the controller stays safe (the sim test can fail)") {
  ControllerNode node(default_config());
  NullPort port;
  LoopStats st;
  ControllerTick t;
  for (std::int64_t k = 0; k < 100; ++k) t = controller_period(node, port, st, k * kMs, 0, 0);
  CHECK(t.safe);
  CHECK(!t.cmd.supply && !t.cmd.exhaust);
  CHECK(node.stats().safe_ticks == 100);
  CHECK(node.stats().sensor_accepted == 0);
  CHECK(port.tx_frames() == 120);  // 100 valve commands, 10 status and 10 supervisor frames
  CHECK(st.tx_errors == 0 && st.tx_nobuf == 0);
}

TEST_CASE("sim: after missed deadlines the plant catches up with the clock") {
  const ControllerNodeConfig c = default_config();
  ControllerNode node(c);
  SimPort port(fake_clock_config(c, 1));
  LoopStats st;
  for (std::int64_t k = 0; k < 100; ++k) period(node, port, st, k);
  CHECK(port.stats().plant_steps == 99);  // sampled at 0, 1, ..., 99 ms
  // The loop wakes 5 periods late (4 deadlines skipped), then runs on.
  period(node, port, st, 104);
  CHECK(port.stats().plant_steps == 104);
  CHECK(port.stats().catch_up_steps == 4);
  CHECK(port.plant().plant().period_index() == 104);
  for (std::int64_t k = 105; k < 110; ++k) period(node, port, st, k);
  CHECK(port.stats().plant_steps == 109);
  // Writes alone (the shutdown frame and its retries) integrate nothing; the plant takes it.
  g_fake_ns = 109 * kMs + 300000;
  send_shutdown(node, port, st);
  CHECK(port.stats().plant_steps == 109);
  CHECK(st.shutdown_sent);
  CHECK(!port.plant().command().supply && !port.plant().command().exhaust);
}

TEST_CASE("sim: stalls of the loop do not starve the reference (a TCU sends on its own clock)") {
  const ControllerNodeConfig c = default_config();
  ControllerNode node(c);
  SimPort port(fake_clock_config(c, 1));
  LoopStats st;
  std::int64_t k = 0;
  for (; k < 1000; ++k) period(node, port, st, k);
  CHECK(!node.safe());
  const std::uint64_t refs = port.stats().reference_frames;
  // Three stalls within ten commands, 52 ms in all: longer than the 50 ms reference timeout if
  // references came every 10 commands instead of every 10 ms.
  for (const std::int64_t gap : {24, 20, 8, 1, 1, 1, 1, 1, 1, 1, 1, 1}) {
    k += gap;
    period(node, port, st, k);
  }
  // Plant periods due at the samples: 1023, 1043, 1051, 1052 ... 1060: 10 ms slots 102, 104,
  // 105 and 106 begin, one reference each.
  CHECK(port.stats().reference_frames - refs == 4);
  CHECK(node.stats().trips == 0);
  CHECK(node.stats().reference_rejected == 0);
  CHECK(!node.safe());
}

TEST_CASE("sim: run_controller on the real clock ends with both valves closed at the plant") {
  const ControllerNodeConfig c = default_config();
  ControllerNode node(c);
  SimPort port(sim_port_config(c, 1));
  LoopStats st;
  volatile std::sig_atomic_t stop = 0;
  run_controller(node, port, st, &stop, 200 * kMs);
  CHECK(st.shutdown_sent);
  CHECK(st.ticks >= 1);
  CHECK(st.ticks + st.overruns >= 195);  // every period ticked or counted missed (see test_loop)
  // ...and none counted that did not pass: the loop's last wait may wake late on a loaded
  // machine (ASan under load: past 201 periods), so the bound is the time the loop really ran.
  CHECK(st.ticks + st.overruns <= std::uint64_t(st.duration_ns / kMs) + 1);
  CHECK(port.stats().valve_frames == st.ticks + 1);  // + the shutdown frame
  CHECK(!node.safe());
  // The shutdown frame reached the plant like every other command, and it is in force.
  CHECK(port.plant().stats().cmd_accepted == port.stats().valve_frames);
  const ValveCommand last = port.plant().command();
  CHECK(!last.supply && !last.exhaust);
}

TEST_CASE("the loop body over the sim port allocates nothing") {
  const ControllerNodeConfig c = default_config(2);
  ControllerNode* node = new ControllerNode(c);
  SimPort* port = new SimPort(fake_clock_config(c, 2));
  LoopStats* st = new LoopStats();
  period(*node, *port, *st, 0);
  const long before = alloc_counter::count();
  for (std::int64_t k = 1; k < 20000; ++k) period(*node, *port, *st, k + k / 5000);  // with catch-ups
  send_shutdown(*node, *port, *st);
  CHECK(alloc_counter::count() - before == 0);
  CHECK(port->stats().catch_up_steps == 3);
  CHECK(!node->safe());
  delete st;
  delete port;
  delete node;
}

TEST_MAIN()
