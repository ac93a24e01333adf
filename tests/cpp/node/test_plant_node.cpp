// The plant simulator node: valve commands in, sensor frames out, dropped valves on timeout.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "node_helpers.hpp"

using namespace helpers;

namespace {
TxFrame valve(bool s, bool e, std::uint8_t counter) {
  TxFrame f;
  f.id = can::kValveCmdId;
  can::encode(can::ValveCmdFrame{s, e, counter}, f.data);
  return f;
}
can::SensorFrame sensor_of(const TxFrame& f) {
  can::SensorFrame s;
  CHECK(can::decode(f.data, f.dlc, s) == can::DecodeStatus::Ok);
  return s;
}
}  // namespace

TEST_CASE("sensor frames: counted, decodable, equal to the plant's sample (within 0.5 um, 1 Pa)") {
  PlantNode n(plant_config());
  for (int k = 0; k < 20; ++k) {
    const TxFrame f = n.tick(k * kMs, k ? 1 : 0);
    const can::SensorFrame s = sensor_of(f);
    CHECK(s.counter == k % 15);
    CHECK_CLOSE(s.x1_m, n.plant().state()(0), 0, 0.25e-6 + 1e-12);
    CHECK_CLOSE(s.p_pa, n.plant().pressure(), 0, 0.5 + 1e-9);
  }
  CHECK(n.stats().periods == 19);
}

TEST_CASE("a fresh supply command fills the chamber; a stale one drops the valves") {
  PlantNode n(plant_config());
  n.tick(0, 0);
  std::uint8_t c = 0;
  for (int k = 1; k <= 50; ++k) {
    CHECK(n.on_frame(can::kValveCmdId, valve(true, false, c).data, 8, k * kMs) == RxResult::Accepted);
    c = can::next_counter(c);
    n.tick(k * kMs, 1);
  }
  const double p_filled = n.plant().pressure();
  CHECK(p_filled > 2e5);
  CHECK(n.stats().stale_periods == 0);
  // Commands stop: after the 5 ms timeout the plant's valves are closed.
  for (int k = 51; k <= 70; ++k) n.tick(k * kMs, 1);
  CHECK(n.stats().stale_periods == 15);  // ticks 56..70
  CHECK(!n.plant().supply_open());
  const double p_hold = n.plant().pressure();
  n.tick(71 * kMs, 5);  // catching up after missed deadlines: 5 periods
  CHECK(n.stats().periods == 75);
  CHECK_CLOSE(n.plant().pressure(), p_hold, 0.05, 0);  // closed: the air stays (piston moves a bit)
}

TEST_CASE("rejected commands: bad CRC, repeated counter, both valves, foreign IDs") {
  PlantNode n(plant_config());
  TxFrame f = valve(true, false, 0);
  CHECK(n.on_frame(f.id, f.data, 8, 0) == RxResult::Accepted);
  CHECK(n.on_frame(f.id, f.data, 8, 0) == RxResult::BadCounter);
  f = valve(false, true, 1);
  f.data[2] ^= 4;
  CHECK(n.on_frame(f.id, f.data, 8, 0) == RxResult::BadCrc);
  TxFrame both = valve(false, false, 1);
  both.data[1] |= 0x30;  // both bits set, CRC made valid again
  both.data[0] = can::e2e_crc(can::kValveCmdDataId, both.data);
  CHECK(n.on_frame(both.id, both.data, 8, 0) == RxResult::OutOfRange);
  CHECK(n.on_frame(can::kSensorId, f.data, 8, 0) == RxResult::Ignored);
  CHECK(n.on_frame(can::kValveCmdId, f.data, 7, 0) == RxResult::BadDlc);
  CHECK(n.command().supply);  // the last accepted command is kept
}

TEST_CASE("catch-up after a long stall: at most 1000 periods per tick, the rest counted") {
  PlantNode n(plant_config());
  n.tick(0, 0);
  n.tick(kMs, 1);
  CHECK(n.stats().periods == 1);
  n.tick(2 * kMs, 5000000);  // a process stopped for ~83 minutes
  CHECK(n.stats().periods == 1 + std::uint64_t(kMaxCatchUpPeriods));
  CHECK(n.stats().skipped_periods == 5000000 - std::uint64_t(kMaxCatchUpPeriods));
  CHECK(n.plant().period_index() == 1 + kMaxCatchUpPeriods);
  n.tick(3 * kMs, -3);  // nonsense: nothing integrated
  CHECK(n.stats().periods == 1 + std::uint64_t(kMaxCatchUpPeriods));
  n.tick(4 * kMs, kMaxCatchUpPeriods);
  CHECK(n.stats().skipped_periods == 5000000 - std::uint64_t(kMaxCatchUpPeriods));
}

namespace {
// A plant node with one fault from 10 ms on for 20 ms, its frames over 40 ticks.
struct Faulty {
  PlantNode n;
  std::vector<can::SensorFrame> got;  // decoded (counter 15 / NaN when refused)
  std::vector<bool> sent, crc_ok;
  std::vector<double> p_true;  // the plant's pressure at each tick
  explicit Faulty(PlantFaultKind k, double value = std::nan("")) : n(config(k, value)) {
    for (int i = 0; i < 40; ++i) {
      const TxFrame f = n.tick(i * kMs, i ? 1 : 0);
      can::SensorFrame s;
      crc_ok.push_back(can::decode(f.data, f.dlc, s) == can::DecodeStatus::Ok);
      got.push_back(s);
      sent.push_back(n.sensor_sent());
      p_true.push_back(n.plant().pressure());
    }
  }
  static PlantNodeConfig config(PlantFaultKind k, double value) {
    PlantNodeConfig c = plant_config();
    c.plant.x1_init = 5e-3;
    PlantFault f;
    f.kind = k;
    f.start = 9.5e-3;  // half a period off the ticks: plant times 10..29 ms, ticks 11..30
    f.duration = 20e-3;
    f.value = value;
    c.faults.push_back(f);
    return c;
  }
};
}  // namespace

TEST_CASE("sensor faults change the frames only while they hold; counters and CRCs as a sensor sends them") {
  // Plant time at tick i is (i - 1) ms: the fault holds on ticks 11..30.
  Faulty frozen(PlantFaultKind::PositionFrozen);
  for (int i = 11; i <= 30; ++i) CHECK(frozen.got[i].x1_m == frozen.got[10].x1_m);
  Faulty offset(PlantFaultKind::PressureOffset, 1e5);
  for (int i = 0; i < 40; ++i)  // added while it holds, the true reading again after
    CHECK_CLOSE(offset.got[i].p_pa - offset.p_true[i], i >= 11 && i <= 30 ? 1e5 : 0.0, 0, 1.0);
  Faulty jump(PlantFaultKind::PositionJump);
  int moved = 0;
  for (int i = 12; i <= 30; ++i) moved += std::fabs(jump.got[i].x1_m - jump.got[i - 1].x1_m) > 1e-3;
  CHECK(moved >= 15);
  Faulty silent(PlantFaultKind::SensorSilent);
  for (int i = 0; i < 40; ++i) CHECK(silent.sent[i] == (i < 11 || i > 30));
  Faulty crc(PlantFaultKind::CrcError, 0.5);
  int bad = 0;
  for (int i = 0; i < 40; ++i) bad += !crc.crc_ok[i];
  CHECK(bad == 10);                                  // every other frame of the 20
  CHECK(crc.crc_ok[11] != crc.crc_ok[12]);
  Faulty counter(PlantFaultKind::CounterError);
  for (int i = 12; i <= 30; ++i) CHECK(counter.got[i].counter == counter.got[11].counter);  // frozen counter
  CHECK(counter.got[31].counter != counter.got[30].counter);
  Faulty forged(PlantFaultKind::ForgedSender);
  TxFrame g;
  CHECK(!forged.n.forged_frame(g));  // the last tick (39) is after the fault
}

TEST_CASE("valve and supply faults act on the plant, whatever the command says") {
  PlantNodeConfig c = plant_config();
  PlantFault f;
  f.kind = PlantFaultKind::SupplyStuckOpen;
  c.faults.push_back(f);
  PlantNode open(c);
  for (int i = 0; i < 50; ++i) open.tick(i * kMs, i ? 1 : 0);  // no command at all: dropped valves
  CHECK(open.plant().supply_open());
  CHECK(open.plant().state()(0) > 1e-3);  // the air came in
  c.faults[0].kind = PlantFaultKind::SupplyLoss;  // vented: nothing to supply
  PlantNode lost(c);
  std::uint8_t k = 0;
  for (int i = 0; i < 50; ++i) {
    const TxFrame v = valve(true, false, k);
    k = can::next_counter(k);
    lost.on_frame(v.id, v.data, v.dlc, i * kMs);
    lost.tick(i * kMs, i ? 1 : 0);
  }
  CHECK(lost.plant().supply_open());
  CHECK(lost.plant().air_in() == 0.0);
  CHECK(lost.plant().supply_pressure() == c.plant.model.P0);
  c.faults[0].start = -1;
  CHECK(c.validate().find("faults") != std::string::npos);
}

TEST_CASE("catching up after a stall: each period runs on the command in force then, by receive time") {
  PlantNode n(plant_config());
  n.tick(0, 0);
  // A stalled loop: the commands arrived at 1, 2 and 3 ms and are read together at 4 ms.
  const bool supply[] = {true, true, false};
  for (int i = 0; i < 3; ++i) {
    const TxFrame v = valve(supply[i], false, static_cast<std::uint8_t>(i));
    n.on_frame(v.id, v.data, v.dlc, (i + 1) * kMs);
  }
  n.tick(4 * kMs, 4);
  // Periods ending at 1..4 ms: open (arrived at 1 ms), open, closed, closed.
  Plant ref(plant_config().plant);
  for (bool s : {true, true, false, false}) ref.step(ValveCommand{s, false});
  CHECK(n.plant().air_in() == ref.air_in());
  CHECK(n.plant().state() == ref.state());
  CHECK(n.stats().stale_periods == 0);
}

TEST_CASE("with faults injected, ticking and copying a plant node allocate nothing (the loop's warm-up copies it)") {
  PlantNodeConfig c = plant_config();
  for (int k = 0; k < kPlantFaultKinds; ++k) {
    PlantFault f;
    f.kind = static_cast<PlantFaultKind>(k);
    f.start = 0.01 * k;
    f.duration = 0.02;
    f.value = k == static_cast<int>(PlantFaultKind::PositionOffset) ? 1e-3 : std::nan("");
    CHECK(c.faults.push_back(f) == (k < kMaxPlantFaults));
  }
  PlantNode n(c);
  PlantNode shadow(c);
  const long before = alloc_counter::count();
  for (int i = 0; i < 400; ++i) {
    const TxFrame v = valve(i % 50 < 20, false, static_cast<std::uint8_t>(i % 15));
    n.on_frame(v.id, v.data, v.dlc, i * kMs);
    n.tick(i * kMs, i ? 1 : 0);
    shadow = n;
    shadow.tick(i * kMs + kMs / 2, 1);
  }
  CHECK(alloc_counter::count() == before);
  CHECK(n.stats().sensor_corrupted > 0 && n.stats().sensor_suppressed > 0 && n.stats().forged_sent > 0);
}

TEST_MAIN()

TEST_CASE("the plant node counts each sensor frame it corrupted once: a CRC error or a changed reading") {
  // stats().sensor_corrupted is the run summary's fault_corrupted: the frames a fault changed.
  Faulty crc(PlantFaultKind::CrcError, 0.5);
  CHECK(crc.n.stats().sensor_corrupted == 10);   // every other frame of the 20 (the case above)
  Faulty every(PlantFaultKind::CrcError);
  CHECK(every.n.stats().sensor_corrupted == 20);
  Faulty offset(PlantFaultKind::PressureOffset, 1e5);
  CHECK(offset.n.stats().sensor_corrupted == 20);
  Faulty frozen(PlantFaultKind::PositionFrozen);
  CHECK(frozen.n.stats().sensor_corrupted == 20);
  // spaced() takes a sum within 1e-9 of a whole frame as due (ten rates of 0.1 sum to
  // 0.9999999999999999): a rate 1e-9 short of 1 is due on the fault's first frame; then 2e-9
  // short, it skips the next one.
  Faulty near_one(PlantFaultKind::CrcError, 1.0 - 1e-9);
  CHECK(!near_one.crc_ok[11] && near_one.crc_ok[12] && near_one.n.stats().sensor_corrupted == 19);
  Faulty tenth(PlantFaultKind::CrcError, 0.1);
  CHECK(tenth.n.stats().sensor_corrupted == 2);
}

TEST_CASE("the plant node counts each frame of the second sender once: stats().forged_sent") {
  // stats().forged_sent is the run summary's fault_forged. A ForgedSender fault holding on ticks
  // 11..30 (Faulty's timing: plant times 10..29 ms) sends one forged frame on each: 20, the
  // number of ticks forged_frame() offers one.
  PlantNode n(Faulty::config(PlantFaultKind::ForgedSender, std::nan("")));
  int offered = 0, first = -1, last = -1;
  for (int i = 0; i < 40; ++i) {
    n.tick(i * kMs, i ? 1 : 0);
    TxFrame f;
    if (n.forged_frame(f)) {
      ++offered;
      if (first < 0) first = i;
      last = i;
    }
  }
  CHECK(first == 11 && last == 30 && offered == 20);
  CHECK(n.stats().forged_sent == 20);
  // Another fault sends none.
  Faulty frozen(PlantFaultKind::PositionFrozen);
  CHECK(frozen.n.stats().forged_sent == 0);
}
