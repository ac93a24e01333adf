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
#include <vector>

#include "can/socketcan.hpp"
#include "node/calibration_file.hpp"
#include "runtime/cli.hpp"
#include "runtime/loop.hpp"
#include "runtime/plant_fault.hpp"
#include "runtime/rt.hpp"
#include "runtime/secoc_setup.hpp"
#include "runtime/summary.hpp"

using namespace clutchctl;
using namespace clutchctl::node;
using namespace clutchctl::runtime;

namespace {

const char* kAbout =
    "clutch-plant: the simulated clutch actuator as a CAN node. Receives valve commands, sends\n"
    "sensor frames every 1 ms.\n"
    "  clutch-plant --can IFACE [--valveset 1|2] [--realistic] [--x1-init-mm MM] [--valve-timeout-ms MS]\n"
    "               [--e2e-profile clutchctl|autosar_p1] [--priority P] [--duration S] [--stats-json FILE]\n"
    "               [--fault KIND@T[+D][:V] ...] [--secoc-key FILE]\n"
    "  --fault injects a fault from T s of plant time on, for D s (default: to the end); KIND and V:\n"
    "  supply-stuck-open, supply-stuck-closed, exhaust-stuck-open, exhaust-stuck-closed;\n"
    "  supply-loss[:bar abs] (default ambient); position-frozen, pressure-frozen, position-jump,\n"
    "  pressure-jump; position-offset:mm, pressure-offset:bar, position-noise:mm (std dev),\n"
    "  pressure-noise:bar; sensor-silent; crc[:fraction], counter[:fraction] (of the frames, evenly\n"
    "  spaced; default 1); forged-sender (docs/SAFETY.md, \"Fault matrix\")";
const char* kExit =
    "exit status: 0 done; 1 runtime failure (CAN interface, --stats-json file); 2 usage error or\n"
    "  a bad --secoc-key file";

const Cli kCli{"clutch-plant"};

}  // namespace

int main(int argc, char** argv) {
  CommonOptions o;
  int valveset = 1, priority = 0;
  bool realistic = false;
  can::E2EProfile profile = can::E2EProfile::Clutchctl;
  double x1_init_mm = 0.0, timeout_ms = 5.0;
  CommandLine cl(kCli, kAbout, kExit, o);
  cl.whole("--valveset", valveset, 1, 2, "the valveset of the simulated actuator (default 1)");
  cl.flag("--realistic", realistic, "valve delays, dead time, orifice flow (Tables II, IV)");
  std::string plant_file;
  cl.text("--plant", plant_file, "FILE.toml",
          "a calibration of `clutchctl calibrate` (clutch.toml): that clutch's model\n"
          "(instead of --valveset / --realistic)");
  cl.number("--x1-init-mm", x1_init_mm, 0, 25, "MM", "initial clutch position [mm] (default 0)");
  cl.number("--valve-timeout-ms", timeout_ms, 1, 10000, "MS",
            "a command older than this counts as both valves closed (default 5)");
  cl.whole("--priority", priority, 0, 99, "SCHED_FIFO priority (default 0: normal scheduling)", "P");
  std::string profile_name = "clutchctl";
  cl.text("--e2e-profile", profile_name, "P", "the E2E CRC variant, as clutchd's safety.e2e.profile (default clutchctl)");
  std::vector<std::string> fault_specs;
  int fault_seed = 1;
  cl.app()
      .add_option("--fault", fault_specs, "inject a fault (repeatable; see above)")
      ->type_name("KIND@T[+D][:V]")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cl.whole("--fault-seed", fault_seed, 0, 1 << 30, "seed of the faults' random draws (default 1)");
  std::string secoc_key;
  cl.text("--secoc-key", secoc_key, "FILE",
          "sign the sensor frames, take only authenticated commands (SecOC,\n"
          "CMAC-AES-128; the key of clutchd: 32 hex digits, root-only file)");
  cl.parse(argc, argv);
  if (profile_name == "autosar_p1") profile = can::E2EProfile::AutosarP1;
  else if (profile_name != "clutchctl") kCli.usage_error("--e2e-profile must be clutchctl or autosar_p1, got " + profile_name);
  if (o.iface.empty()) kCli.usage_error("--can IFACE is required");
  PlantFaults faults;
  for (const std::string& spec : fault_specs) {
    PlantFault f;
    const std::string e = parse_plant_fault(spec, f);
    if (!e.empty()) kCli.usage_error(e);
    if (!faults.push_back(f)) kCli.usage_error("at most " + std::to_string(kMaxPlantFaults) + " --fault options");
  }

  SecocSetup secoc;
  const std::string key_error = setup_secoc(secoc_key, secoc);
  if (!key_error.empty()) {
    std::fprintf(stderr, "clutch-plant: error: %s\n", key_error.c_str());
    return 2;
  }
  PlantNode* node = nullptr;
  try {
    PlantNodeConfig cfg;
    if (!plant_file.empty()) {
      if (realistic) kCli.usage_error("--plant FILE.toml and --realistic: give one");
      const CalibratedPlant cal = load_calibrated_plant(plant_file);
      if (cl.app().count("--valveset") > 0 && cal.valveset != valveset)
        kCli.usage_error(plant_file + " is calibrated for valveset " + std::to_string(cal.valveset));
      cfg.plant = cal.plant;
    } else {
      cfg.plant = valveset_plant(valveset, realistic);
    }
    cfg.plant.x1_init = x1_init_mm * 1e-3;
    cfg.valve_timeout = timeout_ms * 1e-3;
    cfg.e2e_profile = profile;
    cfg.faults = faults;
    cfg.fault_seed = static_cast<std::uint64_t>(fault_seed);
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
