// clutch-plant's --fault KIND@T[+D][:V] (docs/DEPLOY.md) into the twin's PlantFault: the
// command line's syntax and wording, apart from the plant node's logic (node/plant_node.hpp,
// which knows the kinds, their names and their value units). Configure time only.
#pragma once

#include <string>

#include "node/plant_node.hpp"

namespace clutchctl::runtime {

// "KIND@T[+D][:V]" (T, D in s; V in the user's units: mm for position, bar for pressure, mm/s and
// bar/s for a drift, a fraction 0..1 for a rate) into `out` (SI). Returns "" or a one-line error.
std::string parse_plant_fault(const std::string& spec, node::PlantFault& out);

}  // namespace clutchctl::runtime
