// Ports for running clutchd where the kernel has no SocketCAN (benchmarks, CI machines):
//   NullPort  nothing arrives, every write succeeds and is discarded. The controller stays in
//             its safe state (sensor timeout), so this times the loop with the lightest body.
//   SimPort   the rest of the bus in-process: the plant node (the simulated actuator, as
//             clutch-plant runs it) and a transmission controller playing the Fig. 2 benchmark
//             sequence. Every period the controller decodes a fresh sensor frame, runs its full
//             tick and encodes the valve command, exactly as over CAN; only the socket is gone.
// Both have the SocketCanPort read/write interface, so loop.hpp's period functions take them
// unchanged. Real-time safe after construction: fixed buffers, no allocation, no throw, no lock
// (one thread: the loop's own, see SimPort::write).
#pragma once

#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "can/frames.hpp"
#include "can/socketcan.hpp"
#include "node/controller_node.hpp"
#include "node/node_common.hpp"
#include "node/plant_node.hpp"
#include "runtime/rt.hpp"

namespace clutchctl::runtime {

// The OS layer drives the pure node logic (cpp/node, its own namespace) by the node's names.
using namespace clutchctl::node;

class NullPort {
 public:
  can::RxStatus read(can::RxFrame&) noexcept { return can::RxStatus::Empty; }
  can::TxStatus write(std::uint32_t, const std::uint8_t*, std::uint8_t) noexcept {
    ++tx_frames_;
    return can::TxStatus::Ok;
  }
  std::uint64_t tx_frames() const noexcept { return tx_frames_; }

 private:
  std::uint64_t tx_frames_ = 0;
};

// A fixed-capacity FIFO of received frames. The producer (write) and the consumer (read) are
// the same thread, so it needs no atomics; a full ring drops the new frame and counts it, as a
// full socket receive queue would.
template <std::size_t N>
class FrameRing {
 public:
  bool push(const TxFrame& t) noexcept {
    if (n_ == N) {
      ++dropped_;
      return false;
    }
    can::RxFrame& f = buf_[(head_ + n_) % N];
    f = can::RxFrame{};
    f.id = t.id;
    f.dlc = t.dlc;
    std::memcpy(f.data, t.data, 8);
    ++n_;
    return true;
  }
  bool pop(can::RxFrame& out) noexcept {
    if (n_ == 0) return false;
    out = buf_[head_];
    head_ = (head_ + 1) % N;
    --n_;
    return true;
  }
  std::size_t size() const noexcept { return n_; }
  std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  can::RxFrame buf_[N];
  std::size_t head_ = 0, n_ = 0;
  std::uint64_t dropped_ = 0;
};

// The benchmark clutch sequence (Fig. 2 reconstruction, EQUATIONS.md), 4.5 s, played in a loop
// by SimPort's transmission controller. The same table is in python/harness/clutchctl/
// sequences.py and tests/cpp/benchmark_sequence.hpp; tests/cpp/runtime/test_sim_port.cpp checks
// that this copy equals the C++ test one.
struct SimDwell {
  double t_end, ref;  // [s], [m]
};
inline constexpr SimDwell kSimSequence[] = {{0.5, 0.0}, {1.5, 16e-3}, {2.0, 10e-3}, {2.5, 7e-3},
                                            {3.5, 5e-3}, {4.0, 4e-3},  {4.5, 0.0}};
inline constexpr double kSimSequenceLength = 4.5;  // [s]

// The reference of the looped sequence at time t >= 0 [s].
inline double sim_reference(double t) noexcept {
  const double tau = std::fmod(t < 0 ? 0.0 : t, kSimSequenceLength);
  for (const SimDwell& d : kSimSequence)
    if (tau < d.t_end) return d.ref;
  return kSimSequence[sizeof kSimSequence / sizeof kSimSequence[0] - 1].ref;
}

struct SimPortConfig {
  PlantNodeConfig plant;       // its ids must be the controller's (clutchd copies them)
  std::uint32_t reference_id = can::kReferenceId;
  int reference_every = 10;    // periods between reference frames (10 ms, as on the bus)
  std::int64_t period_ns = 1000000;
  // Stretches wall time like run_controller's time_scale (slow emulators only): the plant
  // follows wall clock / time_scale.
  int time_scale = 1;
  // The port's clock; tests pass a fake one. Default: the loop's CLOCK_MONOTONIC.
  std::int64_t (*clock)() noexcept = &rt::now_ns;
};

// What the port saw, for the run summary and tests; the tracking error shows the controller
// really closed the loop (it includes the transients after every reference step).
struct SimStats {
  std::uint64_t valve_frames = 0, status_frames = 0, other_frames = 0;  // written by the node
  std::uint64_t sensor_frames = 0, reference_frames = 0;                // queued for the node
  std::uint64_t plant_steps = 0;        // plant periods integrated
  std::uint64_t catch_up_steps = 0;     // periods asked for beyond one per sample (stalls)
  std::uint64_t rx_dropped = 0;         // ring full (never expected: the loop drains 64)
  std::uint64_t tracked = 0;            // samples in the tracking error
  double sum_abs_err = 0.0, max_abs_err = 0.0;  // |x1 - ref| [m] at each sample
  double mean_abs_err() const noexcept { return tracked ? sum_abs_err / double(tracked) : 0.0; }
};

// The bus as seen from clutchd. The loop thread does everything, in the order of a real period:
//   read()  the first read after a valve command (or at start) integrates the plant up to now
//           with the command in force (wall-clock periods since start, so after missed
//           deadlines it catches up, as clutch-plant does) and queues its sensor frame, plus a
//           reference frame when a new reference_every-period slot of plant time has begun;
//           then, and on later reads, it returns the queued frames in order.
//   write() the valve command goes to the plant node (in force from now); status frames are
//           counted and discarded.
// So each period the controller gets the plant sampled at its own wake-up, driven by the
// command it sent the period before: clutch-plant with zero bus delay. After a stall the sample
// is current too, as on a bus where the plant kept sending; frames carry no receive time.
class SimPort {
 public:
  explicit SimPort(const SimPortConfig& cfg)  // throws std::invalid_argument (configure time)
      : cfg_(cfg), plant_(cfg.plant) {
    if (cfg_.reference_every < 1) cfg_.reference_every = 1;
    if (cfg_.time_scale < 1) cfg_.time_scale = 1;
    if (cfg_.period_ns <= 0) cfg_.period_ns = 1000000;
  }

  can::RxStatus read(can::RxFrame& out) noexcept {
    if (sample_due_) {
      sample_due_ = false;
      sample();
    }
    return rx_.pop(out) ? can::RxStatus::Frame : can::RxStatus::Empty;
  }

  can::TxStatus write(std::uint32_t id, const std::uint8_t* data, std::uint8_t dlc) noexcept {
    if (id == cfg_.plant.ids.valve_cmd) {
      ++stats_.valve_frames;
      plant_.on_frame(id, data, dlc, sim_now());
      sample_due_ = true;
    } else if (id == cfg_.plant.ids.status) {
      ++stats_.status_frames;
    } else {
      ++stats_.other_frames;
    }
    return can::TxStatus::Ok;
  }

  const PlantNode& plant() const noexcept { return plant_; }
  const SimStats& stats() const noexcept { return stats_; }
  double reference() const noexcept { return ref_; }  // [m] the one last sent
  std::size_t pending() const noexcept { return rx_.size(); }

 private:
  // Plant time [ns] of the wall clock now (0 at the first call).
  std::int64_t sim_now() noexcept {
    const std::int64_t t = cfg_.clock();
    if (!started_) {
      t0_ = t;
      started_ = true;
    }
    return (t - t0_) / cfg_.time_scale;
  }

  void sample() noexcept {
    const std::int64_t now = sim_now();
    // Periods due by now, rounded (the wake-ups jitter around the deadlines), never backwards.
    std::int64_t due = (now + cfg_.period_ns / 2) / cfg_.period_ns;
    if (due < steps_) due = steps_;
    const std::int64_t n = due - steps_;
    steps_ = due;
    // PlantNode caps a tick at kMaxCatchUpPeriods (1 s) and counts the rest as skipped.
    const TxFrame s = plant_.tick(now, n > INT_MAX ? INT_MAX : int(n));
    stats_.plant_steps = plant_.stats().periods;
    if (n > 1) stats_.catch_up_steps += std::uint64_t(n - 1);
    if (n > 0) track();
    if (rx_.push(s)) ++stats_.sensor_frames;
    // The transmission controller: one reference frame per reference_every periods of plant
    // time, so after a stall it sends at once, as a real TCU's frame would be waiting (one
    // frame stands for the missed ones; its counter advances by one: no counter jump).
    const std::int64_t slot = steps_ / cfg_.reference_every;
    if (slot != ref_slot_) {
      ref_slot_ = slot;
      send_reference(double(steps_) * double(cfg_.period_ns) * 1e-9);
    }
    stats_.rx_dropped = rx_.dropped();
  }

  // Tracking error of this sample against the reference in force.
  void track() noexcept {
    const double e = std::fabs(plant_.plant().state()(0) - ref_);
    ++stats_.tracked;
    stats_.sum_abs_err += e;
    if (e > stats_.max_abs_err) stats_.max_abs_err = e;
  }

  void send_reference(double t) noexcept {
    ref_ = sim_reference(t);
    TxFrame f;
    f.id = cfg_.reference_id;
    can::encode(can::ReferenceFrame{ref_, true, can::TypeCode::Unspecified, ref_counter_}, f.data);
    ref_counter_ = can::next_counter(ref_counter_);
    if (rx_.push(f)) ++stats_.reference_frames;
  }

  SimPortConfig cfg_;
  PlantNode plant_;
  FrameRing<16> rx_;
  SimStats stats_;
  std::int64_t t0_ = 0, steps_ = 0;
  bool started_ = false;
  bool sample_due_ = true;      // a new period began (start, or a valve command was sent)
  std::int64_t ref_slot_ = -1;  // the reference_every-period slot of the last reference sent
  std::uint8_t ref_counter_ = 0;
  double ref_ = 0.0;
};

// What `clutchd --can sim` runs: the realistic plant (Table II/IV valve delays and dead time,
// orifice flow) of the controller's valveset, on the controller's CAN IDs and period; realistic
// = false gives the paper's plant (tests). Configure time (throws std::invalid_argument for a
// valveset other than 1 or 2).
inline SimPortConfig sim_port_config(const ControllerNodeConfig& node, int valveset, int time_scale = 1,
                                     bool realistic = true) {
  SimPortConfig sc;
  sc.plant.plant = valveset_plant(valveset, realistic);
  sc.plant.plant.period = node.controller.period;  // one plant period per tick
  sc.plant.ids = node.ids;
  sc.reference_id = node.ids.reference;
  sc.period_ns = seconds_to_ns(node.controller.period);
  sc.time_scale = time_scale;
  return sc;
}

}  // namespace clutchctl::runtime
