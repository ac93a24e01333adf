// The deploy path allocates nothing: global operator new is counted around many node ticks
// (controller and plant, with faults and recoveries) and around the loop body.
#include <atomic>
#include <cstdlib>
#include <new>

#include "check.hpp"
#include "node_helpers.hpp"
#include "runtime/loop.hpp"

#include "alloc_counter.hpp"

using namespace clutchctl::runtime;
using namespace helpers;

TEST_CASE("the counter counts") {
  const long before = alloc_counter::count();
  int* volatile p = new int(3);  // volatile: the pair must not be elided
  delete p;
  CHECK(alloc_counter::count() - before == 1);
}

TEST_CASE("20000 ticks of both nodes with faults, recoveries, gaps and type switches allocate nothing") {
  for (int vs : {1, 2}) {
    ControllerNodeConfig c = default_config(vs);
    c.safe_state = vs == 2 ? SafeState::Exhaust : SafeState::Hold;
    Bench* b = new Bench(c, plant_config(vs, vs == 2));
    b->record = false;
    const long before = alloc_counter::count();
    for (int k = 0; k < 20000; ++k) {
      b->plant_alive = k % 1500 < 1450;
      if (k % 777 == 0) b->ctrl.on_bus_event(BusEvent::BusOff);
      if (k % 1554 == 5) b->ctrl.on_bus_event(BusEvent::Restarted);  // else traffic clears it
      if (k % 1234 == 0) b->ctrl.on_rx_backlog();
      if (k % 211 == 0) b->plant_alive = false;  // single late frames: the hold
      if (k % 901 == 0) b->ctrl.on_bus_event(BusEvent::TxFailed);
      if (k % 901 == 1) b->ctrl.on_bus_event(BusEvent::TxOk);
      b->ctrl.on_timing(k % 50 * 1000, std::uint64_t(k / 1000));
      if (k % 3001 == 0) {
        TxFrame r = b->tcu.reference(8e-3, true, k % 2 ? can::TypeCode::Local : can::TypeCode::Combined);
        feed(b->ctrl, r, b->now);
      }
      b->step((k / 500) % 2 ? 16e-3 : 5e-3, k % 4000 < 3900);
      b->ctrl.on_bus_event(BusEvent::TxOk);
    }
    CHECK(alloc_counter::count() - before == 0);
    CHECK(b->ctrl.stats().trips > 5);
    // The paths this test is for were taken.
    CHECK(b->ctrl.stats().stale_held > 10);
    CHECK(b->ctrl.stats().stale_closed > 10);
    CHECK(b->ctrl.stats().gap_ticks > 10);
    CHECK(b->ctrl.stats().bus_off_cleared > 5);
    delete b;
  }
}

TEST_CASE("controller IV active, and every type by request: the node allocates nothing") {
  for (int vs : {1, 2}) {
    ControllerNodeConfig c;
    c.controller = valveset_controller(vs, ControllerType::Robust);
    Bench* b = new Bench(c, plant_config(vs, true));
    b->record = false;
    b->ctrl.set_load_estimate(LoadEstimate{1.1 * c.controller.model.Kl, c.controller.model.Ml,
                                           c.controller.model.Ll, 20.0, 0.0, 3});
    const can::TypeCode types[] = {can::TypeCode::Robust, can::TypeCode::Pid, can::TypeCode::Robust,
                                   can::TypeCode::Smc, can::TypeCode::Local, can::TypeCode::Robust};
    int loads = 0;
    const long before = alloc_counter::count();
    for (int k = 0; k < 20000; ++k) {
      b->plant_alive = k % 2500 < 2450;
      if (k % 1234 == 0) b->ctrl.on_rx_backlog();
      if (k % 211 == 0) b->plant_alive = false;
      b->ctrl.on_timing(k % 50 * 1000, std::uint64_t(k / 3000));
      if (k % 2999 == 0) feed(b->ctrl, b->tcu.reference(8e-3, true, types[(k / 2999) % 6]), b->now);
      loads += b->step((k / 700) % 2 ? 14e-3 : 5e-3).has_load;
      b->ctrl.on_bus_event(BusEvent::TxOk);
      (void)b->ctrl.load_estimate();
    }
    CHECK(alloc_counter::count() - before == 0);
    CHECK(loads > 500);
    CHECK(b->ctrl.stats().robust_ticks > 5000);
    CHECK(b->ctrl.load_estimate().updates > 3);  // it learned, from the restored estimate on
    delete b;
  }
}

namespace {
struct NullPort {  // the loop body against a port that swallows everything
  can::RxStatus read(can::RxFrame&) noexcept { return can::RxStatus::Empty; }
  can::TxStatus write(std::uint32_t, const std::uint8_t*, std::uint8_t) noexcept { return can::TxStatus::Ok; }
};
}  // namespace

namespace {
// Sensor frames with kernel receive times, every 500th period a backlog of 100.
struct StampingPort {
  Sender sns;
  TxFrame pending[128];
  int n = 0, next = 0, period = 0;
  std::int64_t now = 0;
  void refill() noexcept {
    n = next = 0;
    const int count = ++period % 500 == 0 ? 100 : 1;
    for (int i = 0; i < count; ++i) pending[n++] = sns.sensor(5e-3, 1.5e5);
  }
  can::RxStatus read(can::RxFrame& f) noexcept {
    if (next >= n) return can::RxStatus::Empty;
    const TxFrame& t = pending[next++];
    f = can::RxFrame{};
    f.id = t.id;
    f.dlc = t.dlc;
    for (int i = 0; i < 8; ++i) f.data[i] = t.data[i];
    f.rx_ns = now - 100000;
    return can::RxStatus::Frame;
  }
  can::TxStatus write(std::uint32_t, const std::uint8_t*, std::uint8_t) noexcept { return can::TxStatus::Ok; }
};
}  // namespace

TEST_CASE("the loop bodies allocate nothing") {
  ControllerNode* n = new ControllerNode(default_config());
  PlantNode* p = new PlantNode(plant_config());
  LoopStats* st = new LoopStats();
  NullPort port;
  ControllerNode* n2 = new ControllerNode(default_config());
  StampingPort* sp = new StampingPort();
  auto* warm = new WarmUp(*n2, 50000);
  const rt::Deadline past(kMs);  // never started: before() rehearses without sleeping
  const long before = alloc_counter::count();
  for (int k = 0; k < 5000; ++k) {
    controller_period(*n, port, *st, k * kMs, 1000, 0);
    plant_period(*p, port, *st, k * kMs, k % 1000 == 999 ? 5000 : 1);
    sp->now = k * kMs;
    sp->refill();
    warm->before(past, *n2, k * kMs);
    controller_period(*n2, *sp, *st, k * kMs, 1000, std::uint64_t(k / 700), NodeClock{});
  }
  CHECK(alloc_counter::count() - before == 0);
  // With clutchd --xcp's slave (connected: its signal block every period).
  auto* slave = new xcp::XcpSlave(*n);
  const std::uint8_t connect[2] = {0xFF, 0};
  slave->on_frame(xcp::kCroId, connect, 2);
  const long before_xcp = alloc_counter::count();
  for (int k = 5000; k < 7000; ++k) controller_period(*n, port, *st, k * kMs, 1000, 0, NodeClock{}, slave);
  CHECK(alloc_counter::count() - before_xcp == 0);
  CHECK(slave->connected());
  delete slave;
  CHECK(st->rx_backlog >= 9);
  CHECK(st->rx_stamped > 5000);
  CHECK(p->stats().skipped_periods > 0);
  CHECK(n2->stats().gap_ticks >= 15);
  delete warm;
  delete sp;
  delete n2;
  delete st;
  delete p;
  delete n;
}

TEST_MAIN()
