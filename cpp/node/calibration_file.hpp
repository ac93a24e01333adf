// clutch.toml, the calibration `clutchctl calibrate` writes (docs/CALIBRATION.md), read where a
// plant preset is accepted in C++: clutch-plant --plant and clutchd's controller.belief. Only its
// [calibration] valveset / base and its [plant] table are read; the [plant] keys are PlantParams'
// registry names (for_each_field), applied over the base preset and validated. Configure time
// only (allocates, throws).
#pragma once

#include <string>

#include "controller/controller.hpp"
#include "plant/truck.hpp"

namespace clutchctl::node {

struct CalibratedPlant {
  int valveset = 1;
  PlantParams plant;
};

// Throws ConfigError (node/config.hpp) "<path>:<line>: <key>: <what>" for a file that is not a
// calibration, an unknown or ill-typed [plant] key, or parameters outside their limits.
CalibratedPlant load_calibrated_plant(const std::string& path);

// The controller's belief from a calibrated plant: its model, and IV's valve belief (capacities,
// latencies, orifice flow). What `controller.belief` and Python's controller_params(belief=) do.
void apply_belief(ControllerParams& c, const PlantParams& plant);

}  // namespace clutchctl::node
