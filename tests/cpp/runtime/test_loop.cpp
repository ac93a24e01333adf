// The loop body with a fake port: frames in and out, ENOBUFS, error frames, and the exit path
// (what SIGTERM/SIGINT trigger), without sockets or signals.
#include <csignal>
#include <cstring>
#include <algorithm>
#include <cstddef>
#include <deque>
#include <linux/can/error.h>
#include <vector>

#include "can/socketcan.hpp"
#include "check.hpp"
#include "node_helpers.hpp"
#include "runtime/loop.hpp"
#include "runtime/summary.hpp"

using namespace clutchctl::runtime;
using namespace helpers;

namespace {

struct FakePort {
  std::deque<can::RxFrame> rx;
  std::vector<TxFrame> tx;
  int fail_writes = 0;  // the next n writes fail with ENOBUFS
  volatile std::sig_atomic_t* stop = nullptr;
  std::size_t stop_after = 0;  // set *stop after this many writes
  Sender sns, tcu;

  can::RxStatus read(can::RxFrame& f) {
    if (rx.empty()) return can::RxStatus::Empty;
    f = rx.front();
    rx.pop_front();
    return can::RxStatus::Frame;
  }
  can::TxStatus write(std::uint32_t id, const std::uint8_t* d, std::uint8_t dlc) {
    if (fail_writes > 0) {
      --fail_writes;
      return can::TxStatus::NoBuffer;
    }
    TxFrame f;
    f.id = id;
    f.dlc = dlc;
    for (int i = 0; i < 8; ++i) f.data[i] = d[i];
    tx.push_back(f);
    if (stop && stop_after && tx.size() >= stop_after) *stop = 1;
    // Every write is also the sensors' cue: the next period has a sample and a reference.
    if (id == can::kValveCmdId) push_inputs();
    return can::TxStatus::Ok;
  }
  void push(const TxFrame& t) {
    can::RxFrame f;
    f.id = t.id;
    f.dlc = t.dlc;
    for (int i = 0; i < 8; ++i) f.data[i] = t.data[i];
    rx.push_back(f);
  }
  int n = 0;
  void push_inputs() {
    push(sns.sensor(5e-3, 1.5e5));
    if (n++ % 10 == 0) push(tcu.reference(10e-3));
  }
};

std::vector<TxFrame> valve_frames(const FakePort& p) {
  std::vector<TxFrame> v;
  for (const TxFrame& f : p.tx)
    if (f.id == can::kValveCmdId) v.push_back(f);
  return v;
}

}  // namespace

TEST_CASE("the exit path: the stop flag ends the loop and the last frame is both closed") {
  ControllerNode node(fixed_sensor_config());  // a fixed reading
  FakePort port;
  volatile std::sig_atomic_t stop = 0;
  port.stop = &stop;
  port.stop_after = 60;  // ~50 ticks with status frames
  port.push_inputs();
  LoopStats st;
  run_controller(node, port, st, &stop, 0);
  const std::vector<TxFrame> v = valve_frames(port);
  CHECK(st.shutdown_sent);
  CHECK(v.size() >= 2);
  // It was supplying (far below the target) before the stop...
  bool supplied = false;
  for (std::size_t i = 0; i + 1 < v.size(); ++i) supplied |= valves_of(v[i]).supply;
  CHECK(supplied);
  // ...and the last frame it sent closes both.
  CHECK(port.tx.back().id == can::kValveCmdId);
  const can::ValveCmdFrame last = valves_of(port.tx.back());
  CHECK(!last.supply && !last.exhaust);
  CHECK(last.counter != can::kCounterInvalid);
}

TEST_CASE("--duration ends the loop too, with the shutdown frame") {
  ControllerNode node(fixed_sensor_config());  // a fixed reading
  FakePort port;
  volatile std::sig_atomic_t stop = 0;
  LoopStats st;
  run_controller(node, port, st, &stop, 30 * kMs);
  // Every period of the 30 ms is ticked or counted as missed (a loaded machine may deschedule
  // the test for several periods: how many it ticks is the machine's, not the loop's doing).
  CHECK(st.ticks >= 1);
  CHECK(st.ticks + st.overruns >= 28);
  // ...and none counted that did not pass (the last wait may wake late: the time it really ran).
  CHECK(st.ticks + st.overruns <= std::uint64_t(st.duration_ns / kMs) + 1);
  CHECK(st.shutdown_sent);
  CHECK(st.lateness.count() == st.ticks);
}

// A controller loop on the fake port, one controller_period per call, `now` advancing 1 ms.
struct Loop {
  ControllerNode node{fixed_sensor_config()};  // a fixed reading
  FakePort port;
  LoopStats st;
  std::int64_t now = 0;
  Loop() { port.push_inputs(); }
  ControllerTick period(std::int64_t lateness = 0, std::uint64_t overruns = 0) {
    const ControllerTick t = controller_period(node, port, st, now, lateness, overruns);
    now += kMs;
    return t;
  }
  ControllerTick run(int periods) {  // 30 periods: past the start-up safe state
    ControllerTick t;
    for (int k = 0; k < periods; ++k) t = period();
    return t;
  }
  void error_frame(std::uint32_t error_class, bool first = false) {
    can::RxFrame e;
    e.error = true;
    e.error_class = error_class;
    if (first) port.rx.push_front(e);
    else port.rx.push_back(e);
  }
};

TEST_CASE("ENOBUFS on the valve command: counted, trips the safe state, clears on success") {
  Loop l;
  l.run(30);
  CHECK(!l.node.safe());
  l.port.fail_writes = 1;
  l.period();
  CHECK(l.st.tx_nobuf == 1);
  const ControllerTick t = l.period();
  CHECK(t.safe);
  CHECK(t.active & can::fault::kTxFailed);
  // The fault clears with the next successful write and the node recovers.
  l.port.push_inputs();
  CHECK(!l.run(30).safe);
}

TEST_CASE("error frames: bus-off trips, restart clears; classification is by class bits") {
  std::uint8_t d[8] = {0};
  CHECK(can::classify_error(CAN_ERR_BUSOFF, d) == can::ErrorKind::BusOff);
  CHECK(can::classify_error(CAN_ERR_RESTARTED, d) == can::ErrorKind::Restarted);
  CHECK(can::classify_error(CAN_ERR_CRTL, d) == can::ErrorKind::Other);
  d[1] = CAN_ERR_CRTL_TX_PASSIVE;
  CHECK(can::classify_error(CAN_ERR_CRTL, d) == can::ErrorKind::ErrorPassive);
  CHECK(can::classify_error(0, d) == can::ErrorKind::None);

  Loop l;
  l.run(30);
  l.error_frame(CAN_ERR_BUSOFF);
  const ControllerTick t = l.period();
  CHECK(l.st.error_frames == 1);
  CHECK(t.safe);
  CHECK(t.active & can::fault::kCanBusOff);
  l.error_frame(CAN_ERR_RESTARTED);
  CHECK(!l.run(30).safe);
}

TEST_CASE("read cap: a backlog of more than 64 frames makes a closed gap tick, then it acts") {
  Loop l;
  CHECK(l.run(30).cmd.supply);
  // 80 sensor frames queued (say, a stalled sender flushing its queue): 64 are read now.
  for (int i = 0; i < 80; ++i) l.port.push(l.port.sns.sensor(5e-3, 1.5e5));
  ControllerTick t = l.period();
  CHECK(l.st.rx_backlog == 1);
  CHECK(!t.cmd.supply && !t.cmd.exhaust && !t.safe);
  CHECK(l.node.stats().gap_ticks == 1);
  CHECK(l.port.rx.size() > 16);  // the rest (and this period's inputs) wait for the next period
  t = l.period();
  CHECK(l.st.rx_backlog == 1);
  CHECK(t.cmd.supply);
  CHECK(l.node.stats().gap_ticks == 1);
  CHECK(l.node.stats().sensor_rejected == 0);
}

TEST_CASE("overruns reported by the loop make one closed gap tick") {
  Loop l;
  CHECK(l.run(30).cmd.supply);
  l.now += 3 * kMs;  // the loop slept through 3 deadlines
  ControllerTick t = l.period(200000, 3);
  CHECK(!t.cmd.supply && !t.safe);
  t = l.period(0, 3);
  CHECK(t.cmd.supply);
  CHECK(l.node.stats().gap_ticks == 1);
}

TEST_CASE("kernel receive times: a frame's age counts from its arrival, not from its read") {
  // After a stall the queued frames are as old as they are: the newest sensor frame arrived
  // 8 ms ago (the sender stopped during the stall), so the 5 ms timeout trips although the
  // frame was read just now. Without a timestamp (rx_ns = 0) the read time is used.
  for (const bool stamped : {false, true}) {
    Loop l;
    l.run(30);
    CHECK(!l.node.safe());
    l.port.rx.clear();
    l.port.push(l.port.sns.sensor(5e-3, 1.5e5));
    if (stamped) l.port.rx.back().rx_ns = l.now - 8 * kMs;
    const ControllerTick t = l.period();
    CHECK(l.st.rx_stamped == (stamped ? 1u : 0u));
    CHECK(t.safe == stamped);
    CHECK(bool(t.active & can::fault::kSensorTimeout) == stamped);
  }
  // A stamp later than the period's own time (the frame came in between the clock read and the
  // socket read) counts as now; wall time maps to node time like `now` with --time-scale.
  const NodeClock c{1000 * kMs, 4};
  CHECK(c.to_node(1000 * kMs) == 1000 * kMs);
  CHECK(c.to_node(1040 * kMs) == 1010 * kMs);
  CHECK(NodeClock{}.to_node(123) == 123);
  ControllerNode node(fixed_sensor_config());  // a fixed reading
  FakePort port;
  LoopStats st;
  port.push(port.sns.sensor(5e-3, 1.5e5));
  port.rx.back().rx_ns = 50 * kMs;
  controller_period(node, port, st, 10 * kMs, 0, 0);
  // Accepted at 10 ms (not 50): still fresh 5 ms later, timed out 6 ms later.
  CHECK(!(node.tick(15 * kMs).active & can::fault::kSensorTimeout));
  CHECK(node.tick(16 * kMs).active & can::fault::kSensorTimeout);
}

TEST_CASE("bus-off, then the interface goes down and up (no RESTARTED): traffic clears it") {
  Loop l;
  l.run(30);
  l.error_frame(CAN_ERR_BUSOFF, /*first=*/true);
  ControllerTick t = l.period();
  CHECK(t.safe && (t.active & can::fault::kCanBusOff));
  int back = -1;
  for (int k = 1; k <= 40 && back < 0; ++k) {
    t = l.period();
    if (!t.safe) back = k;
  }
  CHECK(l.node.stats().bus_off_cleared == 1);
  CHECK(back >= 10);
  CHECK(back <= 21);
}

TEST_CASE("summary: JSON has the percentiles and fault names") {
  LoopStats st;
  for (int i = 0; i < 1000; ++i) st.lateness.add(i * 1000);
  st.ticks = 1000;
  ControllerNodeStats cs;
  cs.faults_ever = can::fault::kSensorTimeout | can::fault::kTxFailed;
  SummaryExtra x;
  x.node = "clutchd";
  x.interface = "vcan0";
  x.controller = &cs;
  const std::string j = summary_json(st, x);
  CHECK(j.find("\"p50\": 500") != std::string::npos);
  CHECK(j.find("\"p999\": 999") != std::string::npos);
  CHECK(j.find("\"faults_ever\": [\"SensorTimeout\", \"TxFailed\"]") != std::string::npos);
  for (const char* k : {"\"rx_stamped\": 0", "\"rx_backlog\": 0", "\"stale_held\": 0", "\"stale_closed\": 0",
                        "\"gap_ticks\": 0", "\"bus_off_cleared\": 0"})
    CHECK(j.find(k) != std::string::npos);
  PlantNodeStats ps;
  ps.skipped_periods = 4000;
  SummaryExtra px;
  px.node = "clutch-plant";
  px.plant = &ps;
  CHECK(summary_json(st, px).find("\"skipped_periods\": 4000") != std::string::npos);
  CHECK(summary_text(st, px).find("4000 skipped") != std::string::npos);
  CHECK(summary_text(st, x).find("p99.9 999") != std::string::npos);
}

TEST_CASE("the warm-up rehearses on a shadow: the live node's frames are bit-identical with it") {
  // A deadline never started lies in the past: before() rehearses and returns without sleeping.
  const rt::Deadline past(kMs);
  for (ControllerType type : {ControllerType::Local, ControllerType::Robust}) {
    ControllerNodeConfig c;
    c.controller = valveset_controller(2, type);
    Bench* plain = new Bench(c, plant_config(2, true));
    Bench* warmed = new Bench(c, plant_config(2, true));
    auto* warm = new WarmUp(warmed->ctrl, 50000);
    int differ = 0, opened = 0;
    for (int k = 0; k < 4000; ++k) {
      const double ref = (k / 700) % 2 ? 14e-3 : 5e-3;
      // And a sensor outage (the plant runs on: with the plant frozen instead, its valves
      // would close 50 ms late in plant time, which the rationality monitors rightly refuse).
      plain->sensor_link = warmed->sensor_link = k % 1500 < 1450;
      warm->before(past, warmed->ctrl, warmed->now);
      const ControllerTick a = plain->step(ref), b = warmed->step(ref);
      differ += std::memcmp(a.valve.data, b.valve.data, 8) != 0 || a.has_status != b.has_status ||
                (a.has_status && std::memcmp(a.status.data, b.status.data, 8) != 0);
      opened += a.cmd.supply || a.cmd.exhaust;
    }
    CHECK(differ == 0);
    CHECK(opened > 50);  // the valves did move: the comparison covered the control law
    CHECK(plain->ctrl.stats().trips == warmed->ctrl.stats().trips && plain->ctrl.stats().trips >= 2);
    delete warm;
    delete warmed;
    delete plain;
  }
}

TEST_CASE("XCP in the loop: the command read, answered before the tick, DAQ after the control frames") {
  ControllerNode node(fixed_sensor_config());
  xcp::XcpSlave slave(node);
  FakePort port;
  LoopStats st;
  const auto command = [&](std::initializer_list<std::uint8_t> c) {
    TxFrame f;
    f.id = xcp::kCroId;
    f.dlc = std::uint8_t(c.size());
    std::size_t i = 0;
    for (std::uint8_t v : c) f.data[i++] = v;
    port.push(f);
  };
  command({0xFF, 0});  // CONNECT
  port.push_inputs();
  controller_period(node, port, st, 0, 0, 0, NodeClock{}, &slave);
  CHECK(slave.connected());
  CHECK(port.tx.size() >= 2 && port.tx[0].id == xcp::kDtoId && port.tx[0].data[0] == 0xFF);
  CHECK(port.tx.size() >= 2 && port.tx[1].id == can::kValveCmdId);
  CHECK(st.rx_ignored == 0);  // the slave took it, not the node
  // A DAQ list of one ODT (x1): its frame goes out after the tick's own frames.
  std::int64_t now = 0;
  const std::uint32_t a = xcp::kSignalBase + std::uint32_t(offsetof(xcp::Signals, x1));
  for (auto c : {std::vector<std::uint8_t>{0xD6}, {0xD5, 0, 1, 0}, {0xD4, 0, 0, 0, 1}, {0xD3, 0, 0, 0, 0, 1},
                 {0xE2, 0, 0, 0, 0, 0},
                 {0xE1, 0xFF, 4, 0, std::uint8_t(a), std::uint8_t(a >> 8), std::uint8_t(a >> 16), std::uint8_t(a >> 24)},
                 {0xE0, 0, 0, 0, 0, 0, 1, 0}, {0xDE, 1, 0, 0}}) {
    TxFrame f;
    f.id = xcp::kCroId;
    f.dlc = std::uint8_t(c.size());
    std::copy(c.begin(), c.end(), f.data);
    port.push(f);  // one command per period, as a master waits for each response
    port.tx.clear();
    controller_period(node, port, st, now += kMs, 0, 0, NodeClock{}, &slave);
    CHECK(!port.tx.empty() && port.tx[0].id == xcp::kDtoId && port.tx[0].data[0] == 0xFF);
  }
  CHECK(slave.daq_running());
  port.tx.clear();
  controller_period(node, port, st, now += kMs, 0, 0, NodeClock{}, &slave);
  CHECK(port.tx.size() >= 2 && port.tx.front().id == can::kValveCmdId);
  CHECK(port.tx.back().id == xcp::kDtoId && port.tx.back().data[0] == 0 && port.tx.back().dlc == 5);
}

// The warm-up mirrors the live node (ControllerNode::mirror) instead of copying all of it: the
// rehearsal on the mirror must be the rehearsal on a full copy, bit for bit, through gaps in
// the sensor stream and a type switch the reference requests.
TEST_CASE("the warm-up's mirror rehearses the next tick exactly as a full copy of the node does") {
  const auto same_frame = [](const TxFrame& a, const TxFrame& b) {
    return a.id == b.id && a.dlc == b.dlc && std::memcmp(a.data, b.data, 8) == 0;
  };
  const auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (ControllerType type : {ControllerType::Combined, ControllerType::Robust}) {
    ControllerNodeConfig c;
    c.controller = valveset_controller(2, type);
    Bench* b = new Bench(c, plant_config(2, true));
    b->record = false;
    auto* full = new ControllerNode(b->ctrl);
    auto* mirror = new ControllerNode(b->ctrl);
    int differ = 0, compared = 0, loads = 0;
    for (int k = 0; k < 3000; ++k) {
      const double ref = (k / 700) % 2 ? 14e-3 : 5e-3;
      b->sensor_link = k % 1500 < 1450;
      // A type request (IV from III, the PID from IV), heard between two periodic references.
      if (k == 1005) feed(b->ctrl, b->tcu.reference(ref, true, type == ControllerType::Robust ? can::TypeCode(5) : can::TypeCode(4)), b->now);
      *full = b->ctrl;
      mirror->mirror(b->ctrl);
      const ControllerTick x = full->rehearse(b->now), y = mirror->rehearse(b->now);
      differ += !same_frame(x.valve, y.valve) || x.has_status != y.has_status || x.has_load != y.has_load ||
                (x.has_status && (!same_frame(x.status, y.status) || !same_frame(x.supervisor, y.supervisor))) ||
                (x.has_load && !same_frame(x.load, y.load)) || x.ctrl.w_law != y.ctrl.w_law ||
                !same_bits(x.ctrl.x3, y.ctrl.x3) || !same_bits(x.ctrl.x3_err, y.ctrl.x3_err) ||
                !same_bits(x.ctrl.Kl_hat, y.ctrl.Kl_hat) || x.safe != y.safe || x.active != y.active;
      loads += x.has_load;
      ++compared;
      b->step(ref);
    }
    CHECK(differ == 0);
    CHECK(compared == 3000 && loads > 50);  // IV ran, before or after the switch
    CHECK(b->ctrl.stats().trips >= 1);       // the outage was seen
    delete mirror;
    delete full;
    delete b;
  }
}

TEST_MAIN()
