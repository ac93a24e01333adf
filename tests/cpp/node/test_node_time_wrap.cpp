// Node times near the int64 wrap: the age of a sample across the wrap is its short real age,
// with no signed overflow. Built with -fsanitize=signed-integer-overflow where the compiler
// has it (cpp/node/CMakeLists.txt), so an overflowing subtraction aborts the test.
#include <cstdint>
#include <limits>

#include "check.hpp"
#include "node_helpers.hpp"

using namespace helpers;

namespace {
constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();

// t + k periods, wrapping modulo 2^64 as a free-running clock does (no signed overflow here).
std::int64_t at(std::int64_t t, std::int64_t k) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(t) + static_cast<std::uint64_t>(k * kMs));
}
}  // namespace

TEST_CASE("controller node: a steady stream across the time wrap trusts its inputs throughout") {
  ControllerNode n(fixed_sensor_config());  // a fixed reading
  Sender sensor, tcu;
  const std::int64_t t0 = kMax - 40 * kMs;  // the wrap falls at tick 40
  bool acted_after_wrap = false;
  for (int k = 0; k < 100; ++k) {
    const std::int64_t now = at(t0, k);
    feed(n, sensor.sensor(1e-3, 1.1e5), now);
    if (k % 10 == 0) feed(n, tcu.reference(5e-3), now);
    const ControllerTick t = n.tick(now);
    if (k > 40) acted_after_wrap = acted_after_wrap || !t.safe;
    if (k > 20) CHECK(!t.safe && t.active == 0);
  }
  CHECK(acted_after_wrap);
  CHECK(n.stats().trips == 0);
  CHECK(n.stats().max_sensor_age_ns == 0);  // every sample read in the tick it arrived
  CHECK(n.stats().faults_ever == 0);
}

TEST_CASE("controller node: silence across the wrap still times out") {
  ControllerNode n(fixed_sensor_config());  // a fixed reading
  Sender sensor, tcu;
  const std::int64_t t0 = kMax - 30 * kMs;  // the wrap falls between ticks 30 and 31
  for (int k = 0; k < 30; ++k) {
    feed(n, sensor.sensor(1e-3, 1.1e5), at(t0, k));
    if (k % 10 == 0) feed(n, tcu.reference(5e-3), at(t0, k));
    n.tick(at(t0, k));
  }
  CHECK(!n.safe());
  // The sensor goes silent at the wrap: the timeout (5 ms) trips on the 6th silent tick.
  ControllerTick t;
  for (int k = 30; k < 35; ++k) t = n.tick(at(t0, k));
  CHECK(!(t.active & can::fault::kSensorTimeout));
  t = n.tick(at(t0, 35));
  CHECK(t.safe && (t.active & can::fault::kSensorTimeout));
  CHECK(n.stats().max_sensor_age_ns == 6 * kMs);
}

TEST_CASE("plant node: a command from before the wrap is fresh after it, then times out") {
  PlantNode p(plant_config());
  const std::int64_t t0 = kMax - 2 * kMs;
  can::ValveCmdFrame cmd{true, false, 0};
  TxFrame f;
  f.id = can::kValveCmdId;
  can::encode(cmd, f.data);
  p.on_frame(f.id, f.data, f.dlc, t0);
  p.tick(at(t0, 3), 1);  // 3 ms later, across the wrap: within the 5 ms valve timeout
  CHECK(p.stats().stale_periods == 0);
  p.tick(at(t0, 6), 1);  // 6 ms: stale
  CHECK(p.stats().stale_periods == 1);
}

TEST_MAIN()
