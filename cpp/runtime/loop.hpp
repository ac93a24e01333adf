// The body of the 1 ms loops of clutchd and clutch-plant, over any port with the
// SocketCanPort interface (read/write), so that tests drive it with a fake port and no signals:
//   wait for the absolute deadline -> read every pending frame -> node tick -> write -> stats.
// The period functions are real-time safe (no allocation, no throw); run_periods owns the
// Deadline and stops on the flag a signal handler sets. The end-of-run summary: summary.hpp.
#pragma once

#include <unistd.h>

#include <climits>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <type_traits>

#include "can/socketcan.hpp"
#include "node/controller_node.hpp"
#include "node/plant_node.hpp"
#include "node/xcp.hpp"
#include "runtime/rt.hpp"

namespace clutchctl::runtime {

// The OS layer drives the pure node logic (cpp/node, its own namespace) by the node's names.
using namespace clutchctl::node;

// A babbling node must not hold the loop: at most this many frames are read per period (the
// kernel keeps the rest for the next one). A period that hits the cap tells the controller
// node (on_rx_backlog): the newest sample may still be queued, so it closes for that tick.
constexpr int kMaxReadsPerPeriod = 64;

// Wall clock -> node time: the node sees t0 + (wall - t0) / scale (time_scale > 1 only in
// slow emulators); identity by default.
struct NodeClock {
  std::int64_t t0 = 0;
  std::int64_t scale = 1;
  std::int64_t to_node(std::int64_t wall_ns) const noexcept {
    return scale <= 1 ? wall_ns : t0 + (wall_ns - t0) / scale;
  }
};

struct LoopStats {
  rt::LatencyStats lateness;          // wake-up lateness of each tick
  std::uint64_t ticks = 0, overruns = 0;
  std::uint64_t rx_frames = 0, rx_ignored = 0, rx_rejected = 0, rx_errors = 0, error_frames = 0;
  std::uint64_t rx_stamped = 0;       // data frames given to the node at their kernel receive time
  std::uint64_t rx_backlog = 0;       // periods that hit kMaxReadsPerPeriod
  std::uint64_t tx_frames = 0, tx_nobuf = 0, tx_errors = 0;
  std::int64_t max_tick_ns = 0;       // longest read -> tick -> write
  std::int64_t duration_ns = 0;
  bool shutdown_sent = false;         // the final safe frame was queued
};

inline BusEvent to_bus_event(can::ErrorKind k) noexcept {
  return k == can::ErrorKind::BusOff ? BusEvent::BusOff
         : k == can::ErrorKind::Restarted ? BusEvent::Restarted
                                          : BusEvent::ErrorPassive;
}

// Reads the pending frames into the node. A frame carries its kernel receive time when the
// port has one (rx_ns, mapped to node time, never later than `now`), else `now`: so timeouts
// count from the arrival, and frames queued during a stall are as old as they are. Returns
// true when the read cap was reached (frames may remain queued).
// xcp (clutchd --xcp): XCP commands go to the slave, not the node.
template <class Node, class Port>
bool drain(Node& node, Port& port, LoopStats& st, std::int64_t now, const NodeClock& clock = NodeClock{},
           xcp::XcpSlave* xcp = nullptr) noexcept {
  can::RxFrame f;
  for (int i = 0; i < kMaxReadsPerPeriod; ++i) {
    f.rx_ns = 0;  // a port that does not stamp leaves it so
    const can::RxStatus r = port.read(f);
    if (r == can::RxStatus::Empty) return false;
    if (r == can::RxStatus::Error) {
      ++st.rx_errors;
      return false;
    }
    if (f.error) {
      ++st.error_frames;
      const can::ErrorKind k = can::classify_error(f.error_class, f.data);
      if constexpr (std::is_same_v<Node, ControllerNode>)
        if (k == can::ErrorKind::BusOff || k == can::ErrorKind::ErrorPassive || k == can::ErrorKind::Restarted)
          node.on_bus_event(to_bus_event(k));
      continue;
    }
    if (f.extended || f.rtr) {
      ++st.rx_ignored;
      continue;
    }
    ++st.rx_frames;
    if (xcp != nullptr && xcp->on_frame(f.id, f.data, f.dlc)) continue;
    std::int64_t at = now;
    if (f.rx_ns > 0) {
      ++st.rx_stamped;
      const std::int64_t a = clock.to_node(f.rx_ns);
      if (a < now) at = a;
    }
    const RxResult res = node.on_frame(f.id, f.data, f.dlc, at);
    if (res == RxResult::Ignored) ++st.rx_ignored;
    else if (res != RxResult::Accepted && res != RxResult::AuthPending) ++st.rx_rejected;
  }
  return true;
}

template <class Port>
can::TxStatus send(Port& port, const TxFrame& f, LoopStats& st) noexcept {
  const can::TxStatus s = port.write(f.id, f.data, f.dlc);
  if (s == can::TxStatus::Ok) ++st.tx_frames;
  else if (s == can::TxStatus::NoBuffer) ++st.tx_nobuf;
  else ++st.tx_errors;
  return s;
}

template <class Port>
void send_all(Port& port, const xcp::Out& out, LoopStats& st) noexcept {
  for (int i = 0; i < out.n; ++i) send(port, out.frame[std::size_t(i)], st);
}

// One accepted calibration write per period on stderr (the journal): snprintf on the stack and
// one write(2), no allocation; the slave keeps the rest for the next periods.
inline void log_xcp_write(xcp::XcpSlave& x) noexcept {
  xcp::CalWrite w;
  if (!x.pop_write(w)) return;
  char line[200];
  const int n = std::snprintf(line, sizeof line, "clutchd: xcp: %s %.17g -> %.17g (applied before tick %llu)\n",
                              x.params()[std::size_t(w.param)].name.c_str(), w.before, w.after,
                              static_cast<unsigned long long>(w.tick + 1));
  if (n > 0) (void)!::write(2, line, n < int(sizeof line) ? std::size_t(n) : sizeof line - 1);
}

// One controller period at time `now` (node time, after the deadline wait); `overruns` is the
// running total (an increase makes this a gap tick, see ControllerNode::on_timing). With an
// XCP slave: its commands answered between the read and the tick (so a calibration write lands
// between two ticks), its DAQ frames sent after the control frames.
template <class Port>
ControllerTick controller_period(ControllerNode& node, Port& port, LoopStats& st, std::int64_t now,
                                 std::int64_t lateness, std::uint64_t overruns,
                                 const NodeClock& clock = NodeClock{}, xcp::XcpSlave* xcp = nullptr) noexcept {
  node.on_timing(lateness, overruns);
  if (drain(node, port, st, now, clock, xcp)) {
    ++st.rx_backlog;
    node.on_rx_backlog();
  }
  if (xcp != nullptr) {
    xcp::Out& out = xcp->tx();
    out.clear();
    xcp->service(out);
    send_all(port, out, st);
  }
  const ControllerTick t = node.tick(now);
  node.on_bus_event(send(port, t.valve, st) == can::TxStatus::Ok ? BusEvent::TxOk : BusEvent::TxFailed);
  if (t.has_valve_auth) send(port, t.valve_auth, st);  // SecOC: right behind its command
  if (t.has_status) send(port, t.status, st);
  if (t.has_load) send(port, t.load, st);
  if (t.has_status) send(port, t.supervisor, st);  // lowest priority: the supervisor's state
  if (xcp != nullptr) {
    xcp::Out& out = xcp->tx();
    out.clear();
    xcp->sample(t, out);
    send_all(port, out, st);
  }
  ++st.ticks;
  return t;
}

// The exit path (SIGTERM, SIGINT, end of the run): queue the both-closed frame, retrying for
// a few periods if the TX queue is full. Returns whether it was queued.
template <class Port>
bool send_shutdown(ControllerNode& node, Port& port, LoopStats& st, int attempts = 10) noexcept {
  const TxFrame f = node.shutdown_frame();
  TxFrame auth;
  const bool secured = node.authenticate(f, auth);
  for (int i = 0; i < attempts; ++i) {
    if (send(port, f, st) == can::TxStatus::Ok) {
      // With SecOC the driver takes the command only with its authentication frame (without
      // it the driver's command timeout closes the valves all the same).
      for (int k = 0; secured && k < attempts && send(port, auth, st) != can::TxStatus::Ok; ++k) {
        timespec ts{0, 1000000};
        nanosleep(&ts, nullptr);
      }
      return st.shutdown_sent = true;
    }
    timespec ts{0, 1000000};
    nanosleep(&ts, nullptr);
  }
  return false;
}

// One plant period: read the valve commands, advance the plant by 1 + missed periods (at most
// kMaxCatchUpPeriods, see PlantNode::tick), send.
template <class Port>
void plant_period(PlantNode& node, Port& port, LoopStats& st, std::int64_t now, int periods,
                  const NodeClock& clock = NodeClock{}) noexcept {
  if (drain(node, port, st, now, clock)) ++st.rx_backlog;
  const TxFrame f = node.tick(now, periods);
  if (node.sensor_sent()) send(port, f, st);  // an injected sensor fault may silence it
  TxFrame auth;
  if (node.take_auth(auth)) send(port, auth, st);  // SecOC: right behind its sensor frame
  TxFrame forged;
  if (node.forged_frame(forged)) send(port, forged, st);
  if (node.forged_auth(auth)) send(port, auth, st);
  ++st.ticks;
}

// The warm-up before each deadline (rt.warm_us; 0 = off). After a 1 ms sleep the period's code
// and data are out of the caches (other tasks or the idle loop ran), and the first tick costs
// about 10x a hot one (benchmarks/cold_tick.cpp, docs/PERFORMANCE.md). So the loop wakes warm_ns
// early, mirrors the live node into a shadow made at start-up (ControllerNode::mirror: the state
// the tick uses, not the configuration nor the idle controllers) and runs the coming tick on it
// (ControllerNode::rehearse: the same code on the same data, the result dropped), then spins
// on the clock to the deadline: the CPU also stays out of idle states, and a wake-up up to
// warm_ns late no longer delays the tick. The live node is only read, so its outputs are
// bit-identical with and without the warm-up. Costs warm_ns of CPU per period.
class WarmUp {
 public:
  // Configure time (copies the node once).
  WarmUp(const ControllerNode& live, std::int64_t warm_ns) : shadow_(live), ns_(warm_ns < 0 ? 0 : warm_ns) {}
  // node_next: node time at the deadline dl waits for next.
  void before(const rt::Deadline& dl, const ControllerNode& live, std::int64_t node_next) noexcept {
    if (ns_ == 0) return;
    const std::int64_t deadline = dl.next();
    rt::sleep_until(deadline - ns_);
    shadow_.mirror(live);  // the state the tick needs, not the whole node (test_runtime_no_alloc)
    shadow_.rehearse(node_next);
    while (rt::now_ns() < deadline) {
    }
  }
  // An XCP calibration write reached the live node: the shadow runs the same parameters.
  void retune(const ControllerParams& p) noexcept { shadow_.retune(p); }

 private:
  ControllerNode shadow_;
  std::int64_t ns_;
};

// The loop both programs run: absolute deadlines of period_ns until *stop is set or
// duration_ns (wall clock) has passed (<= 0: no limit), lateness and busy time recorded, and
// body(now, lateness, overruns, clock) once per period, in node time (see NodeClock), and
// warm(dl, clock) before each wait (WarmUp::before, or nothing).
// time_scale > 1 (tests in slow emulators only) stretches the wall-clock period by that factor
// and gives the node time divided by it, so the node logic runs unchanged on a CPU too slow
// for 1 ms; the lateness statistics stay wall clock. Returns the wall-clock start.
template <class Body, class Warm>
std::int64_t run_periods(std::int64_t period_ns, LoopStats& st, volatile std::sig_atomic_t* stop,
                         std::int64_t duration_ns, int time_scale, Body&& body, Warm&& warm) noexcept {
  const std::int64_t scale = time_scale < 1 ? 1 : time_scale;
  rt::Deadline dl(period_ns * scale);
  const std::int64_t t0 = rt::now_ns();
  const NodeClock clock{t0, scale};
  dl.start();
  while (!*stop) {
    warm(dl, clock);
    const std::int64_t late = dl.wait();
    const std::int64_t now = rt::now_ns();
    if (duration_ns > 0 && now - t0 >= duration_ns) break;
    st.lateness.add(late);
    body(clock.to_node(now), late / scale, dl.overruns(), clock);
    const std::int64_t busy = rt::now_ns() - now;
    if (busy > st.max_tick_ns) st.max_tick_ns = busy;
  }
  st.overruns = dl.overruns();
  return t0;
}

// clutchd's loop (period: the controller's), then the shutdown frame.
// warm: the warm-up (made at configure time from this node), or none.
// xcp: the XCP slave of --xcp (made at configure time), or none.
template <class Port>
void run_controller(ControllerNode& node, Port& port, LoopStats& st, volatile std::sig_atomic_t* stop,
                    std::int64_t duration_ns, int time_scale = 1,
                    WarmUp* warm = nullptr, xcp::XcpSlave* xcp = nullptr) noexcept {
  std::uint64_t retuned = 0;  // accepted XCP writes the warm-up's shadow has
  const std::int64_t t0 = run_periods(
      seconds_to_ns(node.config().controller.period), st, stop, duration_ns, time_scale,
      [&](std::int64_t now, std::int64_t late, std::uint64_t overruns, const NodeClock& clock) noexcept {
        controller_period(node, port, st, now, late, overruns, clock, xcp);
        if (xcp != nullptr) {
          log_xcp_write(*xcp);
          if (warm != nullptr && xcp->stats().writes_accepted != retuned) {
            retuned = xcp->stats().writes_accepted;
            warm->retune(node.config().controller);
          }
        }
      },
      [&](const rt::Deadline& dl, const NodeClock& clock) noexcept {
        if (warm) warm->before(dl, node, clock.to_node(dl.next()));
      });
  send_shutdown(node, port, st);
  st.duration_ns = rt::now_ns() - t0;
}

// clutch-plant's loop (period: the plant's).
template <class Port>
void run_plant(PlantNode& node, Port& port, LoopStats& st, volatile std::sig_atomic_t* stop,
               std::int64_t duration_ns, int time_scale = 1) noexcept {
  bool first = true;
  std::uint64_t seen_overruns = 0;
  const std::int64_t t0 = run_periods(
      seconds_to_ns(node.config().plant.period), st, stop, duration_ns, time_scale,
      [&](std::int64_t now, std::int64_t, std::uint64_t overruns, const NodeClock& clock) noexcept {
        // Simulated time follows real time: integrate the periods the loop missed too (the
        // node caps them at kMaxCatchUpPeriods; the count is clamped here only to fit an int).
        const std::uint64_t missed = overruns - seen_overruns;
        const int periods = first ? 0 : missed >= std::uint64_t(INT_MAX) ? INT_MAX : 1 + static_cast<int>(missed);
        seen_overruns = overruns;
        first = false;
        plant_period(node, port, st, now, periods, clock);
      },
      [](const rt::Deadline&, const NodeClock&) noexcept {});
  st.duration_ns = rt::now_ns() - t0;
}

}  // namespace clutchctl::runtime
