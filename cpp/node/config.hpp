// clutchd's configuration file (TOML subset, docs/DEPLOY.md "Configuration"): the controller
// preset with overrides by ControllerParams field name, CAN IDs, timeouts, safe state, status
// period, real-time settings. Unknown keys are errors. Configure time only.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "node/controller_node.hpp"
#include "node/rt_request.hpp"

namespace clutchctl::node {

struct DaemonConfig {
  ControllerNodeConfig node;   // defaults: valveset 1, controller III, the DBC's IDs
  rt::RtRequest rt;            // priority 80, memory locked
  bool error_frames = true;    // subscribe to SocketCAN error frames (bus-off, error passive)
  int valveset = 1;
  // Controller IV's load estimate, saved at shutdown and restored at start ("" = neither).
  std::string robust_state_file = "/var/lib/clutchd/robust_state.toml";
  // SecOC's key (docs/SAFETY.md "SecOC"): "" = frames are not authenticated. Read at start-up.
  std::string secoc_key_file;
};

// "<file>:<line>: <key>: <what>" (or "<file>: <what>" for a problem of no single line).
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

DaemonConfig parse_config(const std::string& text, const std::string& filename);
DaemonConfig load_config(const std::string& path);  // missing file: ConfigError too

// Every key the file may hold, "table.key", in documentation order (docs/DEPLOY.md is checked
// against it by the tests).
std::vector<std::string> config_keys();

}  // namespace clutchctl::node
