// clutchd: the deploy daemon. Reads sensors and the reference from CAN, runs the controller
// tick every 1 ms on absolute deadlines, sends the valve command and the status, fails safe.
//   clutchd --can can0 --config /etc/clutchctl/clutch.toml [--duration S] [--stats-json FILE]
// docs/DEPLOY.md describes the configuration, the fault codes and the systemd unit.
// --can null / --can sim replace the socket by an in-process port (runtime/sim_port.hpp) for
// machines without SocketCAN: timing benchmarks (benchmarks/loop_timing.py) and smoke tests.
// --xcp answers XCP on CAN (docs/XCP.md); --a2l FILE writes its A2L and exits.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <fstream>
#include <string>

#include "can/socketcan.hpp"
#include "node/a2l.hpp"
#include "node/config.hpp"
#include "node/xcp.hpp"
#include "runtime/robust_state.hpp"
#include "runtime/cli.hpp"
#include "runtime/loop.hpp"
#include "runtime/rt.hpp"
#include "runtime/secoc_setup.hpp"
#include "runtime/sim_port.hpp"
#include "runtime/summary.hpp"

using namespace clutchctl;
using namespace clutchctl::node;
using namespace clutchctl::runtime;

namespace {

const char* kAbout =
    "clutchd: the deploy daemon. Runs the clutch controller every 1 ms on CAN.\n"
    "  clutchd --can IFACE [--config FILE] [--xcp] [--duration S] [--stats-json FILE [--stats-histogram]] [--quiet]\n"
    "  clutchd --a2l FILE [--config FILE]";
const char* kExit =
    "exit status: 0 done (the final both-closed frame queued, the summary written); 1 runtime\n"
    "  failure (CAN interface, final frame, --stats-json file); 2 usage or configuration error";

const Cli kCli{"clutchd"};

// The loop and the summary, for any port type.
template <class Port>
int run_daemon(ControllerNode& node, Port& port, const DaemonConfig& cfg, const std::string& iface,
               const CommonOptions& o, bool histogram, const SimStats* sim, xcp::XcpSlave* slave) {
  SummaryExtra extra;
  extra.interface = iface;
  extra.controller = &node.stats();
  extra.secured = node.secured();
  // The warm-up's shadow of the node: made here (configure time), locked with the rest.
  const auto warm = std::make_unique<WarmUp>(node, std::int64_t(cfg.rt.warm_us) * 1000);
  const std::unique_ptr<LoopStats> st = kCli.run(cfg.rt, extra, [&](LoopStats& s) {
    run_controller(node, port, s, &g_stop, o.duration_ns(), o.time_scale, warm.get(), slave);
  });
  if (slave) {
    xcp::CalWrite w;  // the writes the loop had no period left to log
    while (slave->pop_write(w))
      std::fprintf(stderr, "clutchd: xcp: %s %.17g -> %.17g (applied before tick %llu)\n",
                   slave->params()[std::size_t(w.param)].name.c_str(), w.before, w.after,
                   static_cast<unsigned long long>(w.tick + 1));
    const xcp::XcpStats& x = slave->stats();
    std::fprintf(stderr, "clutchd: xcp: %llu commands (%llu errors), %llu writes accepted, %llu refused, "
                 "%llu DAQ frames\n", static_cast<unsigned long long>(x.commands),
                 static_cast<unsigned long long>(x.errors), static_cast<unsigned long long>(x.writes_accepted),
                 static_cast<unsigned long long>(x.writes_refused), static_cast<unsigned long long>(x.daq_frames));
  }

  std::string text = summary_text(*st, extra);
  if (sim) text += sim_text(*sim);
  int rc = st->shutdown_sent ? 0 : 1;
  if (!st->shutdown_sent) std::fprintf(stderr, "clutchd: error: the final both-closed frame could not be queued\n");
  const bool written = kCli.report(o, text, [&] {
    Json j = summary_doc(*st, extra);
    if (sim) j["sim"] = sim_json(*sim);
    if (histogram) j["lateness_histogram_us"] = histogram_json(st->lateness);
    return json_text(j);
  });
  return written ? rc : 1;
}

// Controller IV's saved load estimate (robust.state_file), checked against the projection of
// this configuration. A missing or bad file is a warning: IV then starts from the preset. A
// path naming something that is not such a file is a configuration error (false): it would be
// overwritten at shutdown.
bool restore_load(ControllerNode& node, const DaemonConfig& cfg) {
  if (cfg.robust_state_file.empty()) return true;
  const ControllerParams& p = cfg.node.controller;
  const LoadStateRead r = read_load_state(cfg.robust_state_file, load_range(p.model, p.robust));
  if (r.status == LoadStateRead::Status::Foreign) {
    std::fprintf(stderr, "clutchd: config error: robust.state_file %s\n", r.message.c_str());
    return false;
  }
  if (r.status == LoadStateRead::Status::Ok) {
    node.set_load_estimate(r.estimate);
    const LoadEstimate L = node.load_estimate();
    std::fprintf(stderr,
                 "clutchd: controller IV starts from the saved load estimate %s: Kl %g N, Ml %g N/m, "
                 "Ll %g 1/m, Fc %g N, %d rest points\n",
                 cfg.robust_state_file.c_str(), L.Kl, L.Ml, L.Ll, L.Fc, L.updates);
  } else if (r.status == LoadStateRead::Status::Bad || p.type == ControllerType::Robust) {
    std::fprintf(stderr, "clutchd: warning: %s; controller IV starts from the preset load\n", r.message.c_str());
  }
  return true;
}

// At shutdown only, and only if IV ran: the file is never touched on the 1 ms path.
void save_load(const ControllerNode& node, const DaemonConfig& cfg) {
  if (cfg.robust_state_file.empty() || node.stats().robust_ticks == 0) return;
  const LoadEstimate L = node.load_estimate();
  const std::string e = write_load_state(cfg.robust_state_file, L);
  if (!e.empty())
    std::fprintf(stderr, "clutchd: warning: controller IV's load estimate not saved: %s\n", e.c_str());
  else
    std::fprintf(stderr, "clutchd: controller IV's load estimate saved to %s: Kl %g N, Ml %g N/m, Ll %g 1/m, "
                 "Fc %g N, %d rest points\n", cfg.robust_state_file.c_str(), L.Kl, L.Ml, L.Ll, L.Fc, L.updates);
}

}  // namespace

int main(int argc, char** argv) {
  CommonOptions o;
  std::string config_path, secoc_key, a2l_path;
  bool check_only = false, histogram = false, with_xcp = false;
  CommandLine cl(kCli, kAbout, kExit, o);
  cl.app().get_option("--can")->description(
      "SocketCAN interface (can0, vcan0), or an in-process bus without a kernel CAN:\n"
      "'sim' (the simulated actuator of the configured valveset, realistic plant, and a\n"
      "reference playing the Fig. 2 sequence in a loop) or 'null' (no frames in, frames\n"
      "out discarded: stays in the safe state)");
  cl.text("--config", config_path, "FILE", "TOML configuration (docs/DEPLOY.md); default: built-in defaults");
  cl.flag("--stats-histogram", histogram, "add the lateness histogram (1 us bins) to --stats-json");
  cl.flag("--check-config", check_only, "parse the configuration, print the effective settings, exit");
  cl.text("--secoc-key", secoc_key, "FILE",
          "authenticate frames (SecOC, CMAC-AES-128; overrides secoc.key_file):\n"
          "FILE holds 32 hex digits, readable by root and this user only (0600 or 0400)");
  cl.flag("--xcp", with_xcp, "answer XCP on CAN: measurement, DAQ, calibration (docs/XCP.md)");
  cl.text("--a2l", a2l_path, "FILE", "write the A2L of the XCP slave for this configuration, exit");
  cl.parse(argc, argv);
  if (o.iface.empty() && !check_only && a2l_path.empty()) kCli.usage_error("--can IFACE is required");
  if (histogram && o.stats_path.empty()) kCli.usage_error("--stats-histogram needs --stats-json FILE");

  DaemonConfig cfg;
  try {
    // No file: the built-in defaults, as an empty file gives them (every type's preset).
    cfg = config_path.empty() ? parse_config("", "(built-in defaults)") : load_config(config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "clutchd: config error: %s\n", e.what());
    return 2;
  }
  if (!secoc_key.empty()) cfg.secoc_key_file = secoc_key;
  if (check_only) {
    const ControllerNodeConfig& n = cfg.node;
    std::printf("valveset %d, controller type %d, safe_state %s, recovery %s\n", cfg.valveset,
                int(n.controller.type), to_string(n.safe_state), to_string(n.recovery));
    std::printf("ids: sensor 0x%03X, valve 0x%03X, reference 0x%03X, status 0x%03X, load estimate 0x%03X, "
                "supervisor 0x%03X\n",
                n.ids.sensor, n.ids.valve_cmd, n.ids.reference, n.ids.status, n.ids.load_estimate,
                n.ids.supervisor);
    std::printf("timeouts: sensor %g ms, reference %g ms; e2e_error_limit %d; status every %d ms\n",
                n.sensor_timeout * 1e3, n.reference_timeout * 1e3, n.e2e_error_limit, n.status_every);
    std::printf("e2e: profile %s; sensor window %d (valid: >= %d OK, <= %d errors), reference window %d; "
                "overruns: %d of %d ticks trip\n",
                can::to_string(n.e2e.profile), n.e2e.sensor.window_size, n.e2e.sensor.min_ok_valid,
                n.e2e.sensor.max_error_valid, n.e2e.reference.window_size, n.escalation.overrun_limit,
                n.escalation.overrun_window);
    std::printf("timing: min_open_interval %g s, min_on %g s, min_off %g s, changeover %g s\n",
                n.controller.timing.min_open_interval, n.controller.timing.min_on,
                n.controller.timing.min_off, n.controller.timing.changeover);
    std::printf("controller IV state file: %s\n",
                cfg.robust_state_file.empty() ? "(none)" : cfg.robust_state_file.c_str());
    std::printf("SecOC: %s\n", cfg.secoc_key_file.empty() ? "off" : ("key " + cfg.secoc_key_file).c_str());
    std::printf("rationality monitors: %s\n",
                n.rationality.enabled ? "on" : "OFF (safety.rationality.enabled = false)");
    return 0;
  }
  // A safety function switched off is said where the journal keeps it, at every start.
  if (!cfg.node.rationality.enabled)
    std::fprintf(stderr, "clutchd: warning: the rationality monitors are OFF (safety.rationality.enabled = "
                         "false): a reading that is valid but physically impossible is not detected\n");
  if (!cfg.secoc_key_file.empty() && o.iface == "sim") {
    std::fprintf(stderr, "clutchd: error: --can sim has no SecOC: its simulated sensor does not sign\n");
    return 2;
  }
  // The key before anything else: a key file anyone may read refuses the start.
  SecocSetup secoc;
  const std::string key_error = setup_secoc(cfg.secoc_key_file, secoc);
  if (!key_error.empty()) {
    std::fprintf(stderr, "clutchd: error: %s\n", key_error.c_str());
    return 2;
  }

  // Configure time: everything that allocates happens here.
  ControllerNode* node = nullptr;
  try {
    node = secoc.mac ? new ControllerNode(cfg.node, *secoc.mac, secoc.freshness_start, secoc.reference)
                     : new ControllerNode(cfg.node);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "clutchd: config error: %s\n", e.what());
    return 2;
  }
  if (!restore_load(*node, cfg)) {
    delete node;
    return 2;
  }
  std::unique_ptr<xcp::XcpSlave> slave;
  if (with_xcp || !a2l_path.empty()) slave = std::make_unique<xcp::XcpSlave>(*node);
  if (!a2l_path.empty()) {
    xcp::A2lOptions ao;
#ifdef CLUTCHCTL_VERSION
    ao.version = CLUTCHCTL_VERSION;
#endif
    std::ofstream f(a2l_path);
    f << xcp::a2l_text(*slave, ao);
    f.close();
    delete node;
    if (!f) {
      std::fprintf(stderr, "clutchd: error: cannot write %s\n", a2l_path.c_str());
      return 1;
    }
    std::printf("%s: the A2L of clutchd's XCP slave\n", a2l_path.c_str());
    return 0;
  }
  if (!with_xcp) slave.reset();
  if (o.iface == "sim") {
    SimPort* sim = nullptr;
    try {
      sim = new SimPort(sim_port_config(cfg.node, cfg.valveset, o.time_scale));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "clutchd: error: --can sim: %s\n", e.what());
      delete node;
      return 2;
    }
    const int rc = run_daemon(*node, *sim, cfg, "sim (in-process plant)", o, histogram, &sim->stats(), slave.get());
    save_load(*node, cfg);
    delete sim;
    delete node;
    return rc;
  }
  if (o.iface == "null") {
    NullPort null_port;
    const int rc = run_daemon(*node, null_port, cfg, "null (no bus)", o, histogram, nullptr, slave.get());
    save_load(*node, cfg);
    delete node;
    return rc;
  }
  can::SocketCanPort port;
  // The XCP commands after the frames of the loop: the filter list takes the first n.
  std::uint32_t rx_ids[] = {cfg.node.ids.sensor, cfg.node.ids.reference, cfg.node.ids.sensor_auth,
                            cfg.node.ids.reference_auth, xcp::kCroId};
  int n_ids = node->secured() ? 4 : 2;
  if (slave) rx_ids[n_ids++] = xcp::kCroId;
  const std::string err = port.open(o.iface, rx_ids, n_ids, cfg.error_frames);
  if (!err.empty()) {
    std::fprintf(stderr, "clutchd: error: %s\n", err.c_str());
    delete node;
    return 1;
  }
  const int rc = run_daemon(*node, port, cfg, o.iface, o, histogram, nullptr, slave.get());
  save_load(*node, cfg);
  delete node;
  return rc;
}
