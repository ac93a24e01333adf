// The A2L (ASAM MCD-2 MC) description of the XCP slave (node/xcp.hpp): every controller
// parameter of the registry a CHARACTERISTIC (unit, limits, a COMPU_METHOD; READ_ONLY where a
// live change is refused), every signal a MEASUREMENT, and IF_DATA XCP with XCP_ON_CAN carrying
// the CAN identifiers. Written by `clutchd --a2l OUT` and `clutchctl a2l OUT.a2l` from the very
// tables the slave serves. Configure time only (allocates).
#pragma once

#include <cstdint>
#include <string>

#include "node/xcp.hpp"

namespace clutchctl::node::xcp {

struct A2lOptions {
  std::string project = "clutchctl";
  std::string module = "clutchd";
  std::string version;               // the package version, in the HEADER
  std::uint32_t bitrate = 1000000;   // [bit/s] the bus (docs/CAN.md: use 1 Mbit/s)
};

std::string a2l_text(const XcpSlave& slave, const A2lOptions& opt = {});

}  // namespace clutchctl::node::xcp
