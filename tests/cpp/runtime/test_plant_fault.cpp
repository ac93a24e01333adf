// clutch-plant's --fault KIND@T[+D][:V] (runtime/plant_fault.hpp): the user's units to SI, and
// every mistake one line naming the spec.
#include <cmath>
#include <cstdio>
#include <string>

#include "check.hpp"
#include "runtime/plant_fault.hpp"

using namespace clutchctl;
using namespace clutchctl::node;
using clutchctl::runtime::parse_plant_fault;

TEST_CASE("fault specs: KIND@T[+D][:V] in the user's units, every mistake one line naming it") {
  PlantFault f;
  CHECK(parse_plant_fault("supply-stuck-open@1.5", f).empty());
  CHECK(f.kind == PlantFaultKind::SupplyStuckOpen && f.start == 1.5 && std::isinf(f.duration) && std::isnan(f.value));
  CHECK(parse_plant_fault("position-offset@2+0.5:1.5", f).empty());
  CHECK(f.kind == PlantFaultKind::PositionOffset && f.start == 2.0 && f.duration == 0.5);
  CHECK_CLOSE(f.value, 1.5e-3, 1e-12, 0);  // mm at the command line, m inside
  CHECK(parse_plant_fault("supply-loss@0:5", f).empty());
  CHECK_CLOSE(f.value, 5e5, 1e-12, 0);     // bar abs
  CHECK(parse_plant_fault("crc@1:0.5", f).empty() && f.value == 0.5);
  CHECK(parse_plant_fault("position-drift@0.8+10:1", f).empty() && f.kind == PlantFaultKind::PositionDrift);
  CHECK_CLOSE(f.value, 1e-3, 1e-12, 0);    // mm/s at the command line, m/s inside
  CHECK(parse_plant_fault("pressure-drift@0:0.03", f).empty());
  CHECK_CLOSE(f.value, 3e3, 1e-9, 0);      // bar/s, Pa/s inside
  for (int i = 0; i < kPlantFaultKinds; ++i) {  // every kind's name parses back to it
    const PlantFaultKind k = static_cast<PlantFaultKind>(i);
    const bool needs = k == PlantFaultKind::PositionOffset || k == PlantFaultKind::PressureOffset ||
                       k == PlantFaultKind::PositionNoise || k == PlantFaultKind::PressureNoise ||
                       k == PlantFaultKind::PositionDrift || k == PlantFaultKind::PressureDrift;
    CHECK(parse_plant_fault(std::string(to_string(k)) + "@1" + (needs ? ":1" : ""), f).empty());
    CHECK(f.kind == k);
  }
  const char* bad[][2] = {{"supply-stuck-open", "expected KIND@T"}, {"bogus@1", "unknown kind 'bogus'"},
                          {"crc@x", "onset T"},            {"crc@-1", "onset T"},
                          {"crc@1+0", "duration D"},       {"crc@1:1.5", "in [0, 1] (fraction)"},
                          {"sensor-silent@1:3", "takes no value"}, {"position-offset@1", "needs a value"},
                          {"crc@1:0.5garbage", "(fraction)"}};
  for (const auto& b : bad) {
    const std::string e = parse_plant_fault(b[0], f);
    if (e.find(b[1]) == std::string::npos) std::printf("  %s -> %s\n", b[0], e.c_str());
    CHECK(e.find(b[1]) != std::string::npos);
    CHECK(e.find(b[0]) != std::string::npos);
  }
}

TEST_MAIN()
