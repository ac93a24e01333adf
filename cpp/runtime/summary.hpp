// The end-of-run summary of clutchd and clutch-plant: text for people, JSON for tools
// (--stats-json, built with nlohmann-json). Exit time only: it allocates, and nothing here runs
// inside the loop.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "node/controller_node.hpp"
#include "node/plant_node.hpp"
#include "runtime/loop.hpp"
#include "runtime/rt.hpp"
#include "runtime/sim_port.hpp"

namespace clutchctl::runtime {

// The OS layer drives the pure node logic (cpp/node, its own namespace) by the node's names.
using namespace clutchctl::node;

// Keys in the order they are set (the file reads top-down like the text summary).
using Json = nlohmann::ordered_json;

struct SummaryExtra {
  std::string node, interface;
  std::vector<std::string> rt_warnings;
  const ControllerNodeStats* controller = nullptr;
  const PlantNodeStats* plant = nullptr;
  bool secured = false;  // SecOC on (a key was given)
};
std::string summary_text(const LoopStats& st, const SummaryExtra& x);
// The --stats-json object, and its text (json_text(summary_doc(...))).
Json summary_doc(const LoopStats& st, const SummaryExtra& x);
std::string summary_json(const LoopStats& st, const SummaryExtra& x);
std::vector<std::string> fault_names(std::uint16_t bits);
std::vector<std::string> escalation_names(std::uint8_t bits);  // can::escalation:: bits

// clutchd --can sim: the simulated actuator's summary, one text line and a "sim" object.
std::string sim_text(const SimStats& s);
Json sim_json(const SimStats& s);
// The lateness histogram as a JSON object {"bin": count} (--stats-histogram).
Json histogram_json(const rt::LatencyStats& l);
// The --stats-json file's text: one line per key of the object, ending in a newline; bytes
// that are not UTF-8 (an interface name) are replaced, not an exception.
std::string json_text(const Json& j);

}  // namespace clutchctl::runtime
