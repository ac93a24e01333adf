// clutch-plant: the simulated actuator as a CAN node (same DBC as clutchd), in real time at
// 1 ms, so a bench can close the loop without a truck:
//   clutch-plant --can vcan0 [--valveset 1] [--realistic] [--duration S] [--stats-json FILE]
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

#include "can/socketcan.hpp"
#include "runtime/cli.hpp"
#include "runtime/loop.hpp"
#include "runtime/rt.hpp"
#include "runtime/secoc_setup.hpp"
#include "runtime/summary.hpp"

using namespace clutchctl;
using namespace clutchctl::runtime;

namespace {

const char* kUsage =
    "usage: clutch-plant --can IFACE [--valveset 1|2] [--realistic] [--x1-init-mm MM]\n"
    "                    [--valve-timeout-ms MS] [--priority P] [--duration S] [--stats-json FILE]\n"
    "                    [--secoc-key FILE]\n"
    "  Simulates the clutch actuator: receives valve commands, sends sensor frames every 1 ms.\n"
    "  --realistic        valve delays, dead time, orifice flow (Tables II, IV)\n"
    "  --valve-timeout-ms a command older than this counts as both valves closed (default 5)\n"
    "  --priority P       SCHED_FIFO priority (default 0: normal scheduling)\n"
    "  --secoc-key FILE   sign the sensor frames, take only authenticated commands (SecOC,\n"
    "                     CMAC-AES-128; the key of clutchd: 32 hex digits, root-only file)\n"
    "  --time-scale N     tests in slow emulators only: N ms of wall clock per 1 ms period\n"
    "exit status: 0 done; 1 runtime failure (CAN interface, --stats-json file); 2 usage error or\n"
    "  a bad --secoc-key file\n";

const Cli kCli{"clutch-plant"};

}  // namespace

int main(int argc, char** argv) {
  CommonOptions o;
  int valveset = 1, priority = 0;
  bool realistic = false;
  double x1_init_mm = 0.0, timeout_ms = 5.0;
  std::string secoc_key;
  kCli.parse(argc, argv, kUsage, o, [&](const std::string& a, auto&& value) {
    if (a == "--valveset") valveset = kCli.whole(a, value(), 1, 2);
    else if (a == "--realistic") realistic = true;
    else if (a == "--x1-init-mm") x1_init_mm = kCli.number(a, value(), 0, 25);
    else if (a == "--valve-timeout-ms") timeout_ms = kCli.number(a, value(), 1, 10000);
    else if (a == "--priority") priority = kCli.whole(a, value(), 0, 99);
    else if (a == "--secoc-key") secoc_key = value();
    else return false;
    return true;
  });
  if (o.iface.empty()) kCli.usage_error("--can IFACE is required");

  SecocSetup secoc;
  const std::string key_error = setup_secoc(secoc_key, secoc);
  if (!key_error.empty()) {
    std::fprintf(stderr, "clutch-plant: error: %s\n", key_error.c_str());
    return 2;
  }
  PlantNode* node = nullptr;
  try {
    PlantNodeConfig cfg;
    cfg.plant = valveset_plant(valveset, realistic);
    cfg.plant.x1_init = x1_init_mm * 1e-3;
    cfg.valve_timeout = timeout_ms * 1e-3;
    node = secoc.mac ? new PlantNode(cfg, *secoc.mac, secoc.freshness_start, secoc.reference) : new PlantNode(cfg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "clutch-plant: error: %s\n", e.what());
    return 2;
  }
  can::SocketCanPort port;
  const std::uint32_t rx_ids[] = {node->config().ids.valve_cmd, node->config().ids.valve_cmd_auth};
  const std::string err = port.open(o.iface, rx_ids, secoc.mac ? 2 : 1, false);
  if (!err.empty()) {
    std::fprintf(stderr, "clutch-plant: error: %s\n", err.c_str());
    delete node;
    return 1;
  }

  SummaryExtra extra;
  extra.interface = o.iface;
  extra.plant = &node->stats();
  extra.secured = secoc.mac != nullptr;
  rt::RtRequest req;
  req.priority = priority;
  req.lock_memory = priority > 0;
  req.cpu_dma_latency_us = priority > 0 ? 0 : -1;  // a real-time plant gets what clutchd gets
  const std::unique_ptr<LoopStats> st = kCli.run(req, extra, [&](LoopStats& s) {
    run_plant(*node, port, s, &g_stop, o.duration_ns(), o.time_scale);
  });
  const bool written = kCli.report(o, summary_text(*st, extra), [&] { return summary_json(*st, extra); });
  delete node;
  return written ? 0 : 1;
}
