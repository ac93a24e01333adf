#include "runtime/summary.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace clutchctl::runtime {

std::vector<std::string> fault_names(std::uint16_t bits) {
  std::vector<std::string> out;
  for (const auto& b : can::fault::kBits)
    if (bits & (1u << b.bit)) out.emplace_back(b.name);
  return out;
}

std::vector<std::string> escalation_names(std::uint8_t bits) {
  std::vector<std::string> out;
  for (const auto& b : can::escalation::kBits)
    if (bits & (1u << b.bit)) out.emplace_back(b.name);
  return out;
}

namespace {
const char* e2e_state_name(std::uint8_t s) noexcept { return to_string(static_cast<E2EState>(s)); }
std::string joined(const std::vector<std::string>& v) {
  std::string o;
  for (const std::string& n : v) o += (o.empty() ? "" : ", ") + n;
  return o.empty() ? "none" : o;
}
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
// A measured value in the JSON: 6 significant digits (what the text shows), null if not finite;
// a whole number as an integer ("46", not "46.0"), as the file has always had it.
Json val(double v) {
  if (!std::isfinite(v)) return nullptr;
  const std::string s = num(v);
  if (s.find_first_of(".e") == std::string::npos) return std::strtoll(s.c_str(), nullptr, 10);
  return std::strtod(s.c_str(), nullptr);
}
std::string dump(const Json& v) { return v.dump(-1, ' ', false, Json::error_handler_t::replace); }
// A value on one line, ", " between items and ": " after keys, as the summary has always read.
void one_line(std::string& o, const Json& v) {
  if (!v.is_object() && !v.is_array()) {
    o += dump(v);
    return;
  }
  o += v.is_object() ? '{' : '[';
  bool first = true;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (!first) o += ", ";
    first = false;
    if (v.is_object()) o += dump(it.key()) + ": ";
    one_line(o, it.value());
  }
  o += v.is_object() ? '}' : ']';
}
}  // namespace

std::string json_text(const Json& j) {
  if (!j.is_object()) return dump(j) + "\n";
  std::string o = "{\n";
  std::size_t i = 0;
  for (auto it = j.begin(); it != j.end(); ++it) {
    o += "  " + dump(it.key()) + ": ";
    one_line(o, it.value());
    o += ++i < j.size() ? ",\n" : "\n";
  }
  return o + "}\n";
}

Json summary_doc(const LoopStats& st, const SummaryExtra& x) {
  const rt::LatencyStats& l = st.lateness;
  Json o = Json::object();
  o["node"] = x.node;
  o["interface"] = x.interface;
  o["duration_s"] = val(double(st.duration_ns) * 1e-9);
  o["ticks"] = st.ticks;
  o["overruns"] = st.overruns;
  o["lateness_us"] = {{"p50", val(l.quantile_us(0.5))},  {"p99", val(l.quantile_us(0.99))},
                      {"p999", val(l.quantile_us(0.999))}, {"max", val(double(l.max_ns()) * 1e-3)},
                      {"samples", l.count()},              {"bin_us", 1}};
  o["max_tick_us"] = val(double(st.max_tick_ns) * 1e-3);
  o["rx_frames"] = st.rx_frames;
  o["rx_ignored"] = st.rx_ignored;
  o["rx_rejected"] = st.rx_rejected;
  o["rx_errors"] = st.rx_errors;
  o["error_frames"] = st.error_frames;
  o["rx_stamped"] = st.rx_stamped;
  o["rx_backlog"] = st.rx_backlog;
  o["tx_frames"] = st.tx_frames;
  o["tx_nobuf"] = st.tx_nobuf;
  o["tx_errors"] = st.tx_errors;
  if (x.controller) {
    const ControllerNodeStats& c = *x.controller;
    o["shutdown_sent"] = st.shutdown_sent;
    o["sensor_accepted"] = c.sensor_accepted;
    o["sensor_rejected"] = c.sensor_rejected;
    o["reference_accepted"] = c.reference_accepted;
    o["reference_rejected"] = c.reference_rejected;
    o["stale_ticks"] = c.stale_ticks;
    o["stale_held"] = c.stale_held;
    o["stale_closed"] = c.stale_closed;
    o["gap_ticks"] = c.gap_ticks;
    o["max_sensor_age_us"] = val(double(c.max_sensor_age_ns) * 1e-3);
    o["bus_off_cleared"] = c.bus_off_cleared;
    o["safe_ticks"] = c.safe_ticks;
    o["trips"] = c.trips;
    o["recoveries"] = c.recoveries;
    o["faults_ever"] = fault_names(c.faults_ever);
    o["escalation_trips"] = c.escalation_trips;
    o["escalation_ever"] = escalation_names(c.escalation_ever);
    o["sensor_e2e_state"] = e2e_state_name(c.sensor_e2e_state);
    o["reference_e2e_state"] = e2e_state_name(c.reference_e2e_state);
    o["sender_conflicts"] = c.sender_conflicts;
    o["tracking_trips"] = c.tracking_trips;
    o["drift_trips"] = c.drift_trips;
    o["bus_latches"] = c.bus_latches;
    o["secoc"] = x.secured;
    o["secoc_authenticated"] = c.secoc_authenticated;
    o["secoc_bad_mac"] = c.secoc_bad_mac;
    o["secoc_replayed"] = c.secoc_replayed;
    o["secoc_unpaired"] = c.secoc_unpaired;
  }
  if (x.plant) {
    o["plant_periods"] = x.plant->periods;
    o["cmd_accepted"] = x.plant->cmd_accepted;
    o["cmd_rejected"] = x.plant->cmd_rejected;
    o["stale_periods"] = x.plant->stale_periods;
    o["skipped_periods"] = x.plant->skipped_periods;
    o["fault_suppressed"] = x.plant->sensor_suppressed;  // --fault injections
    o["fault_corrupted"] = x.plant->sensor_corrupted;
    o["fault_forged"] = x.plant->forged_sent;
    o["secoc"] = x.secured;
    o["secoc_authenticated"] = x.plant->secoc_authenticated;
    o["secoc_refused"] = x.plant->secoc_refused;
  }
  o["rt_warnings"] = x.rt_warnings;
  return o;
}

std::string summary_json(const LoopStats& st, const SummaryExtra& x) { return json_text(summary_doc(st, x)); }

std::string summary_text(const LoopStats& st, const SummaryExtra& x) {
  const rt::LatencyStats& l = st.lateness;
  char b[512];
  std::snprintf(b, sizeof b,
                "%s on %s: %.3f s, %llu ticks, %llu overruns\n"
                "  lateness [us]: p50 %s, p99 %s, p99.9 %s, max %s (1 us bins)\n"
                "  frames: rx %llu (rejected %llu, ignored %llu, error frames %llu, kernel-stamped %llu, "
                "read-cap periods %llu), tx %llu (no buffer %llu, errors %llu)\n",
                x.node.c_str(), x.interface.c_str(), double(st.duration_ns) * 1e-9,
                (unsigned long long)st.ticks, (unsigned long long)st.overruns,
                num(l.quantile_us(0.5)).c_str(), num(l.quantile_us(0.99)).c_str(),
                num(l.quantile_us(0.999)).c_str(), num(double(l.max_ns()) * 1e-3).c_str(),
                (unsigned long long)st.rx_frames, (unsigned long long)st.rx_rejected,
                (unsigned long long)st.rx_ignored, (unsigned long long)st.error_frames,
                (unsigned long long)st.rx_stamped, (unsigned long long)st.rx_backlog,
                (unsigned long long)st.tx_frames, (unsigned long long)st.tx_nobuf,
                (unsigned long long)st.tx_errors);
  std::string o = b;
  if (x.controller) {
    const ControllerNodeStats& c = *x.controller;
    const std::string f = joined(fault_names(c.faults_ever));
    std::snprintf(b, sizeof b,
                  "  safe state: %llu trips, %llu recoveries, %llu ticks safe; stale sensor ticks %llu "
                  "(%llu held, %llu closed); gap ticks %llu; faults seen: %s; final both-closed frame %s\n",
                  (unsigned long long)c.trips, (unsigned long long)c.recoveries,
                  (unsigned long long)c.safe_ticks, (unsigned long long)c.stale_ticks,
                  (unsigned long long)c.stale_held, (unsigned long long)c.stale_closed,
                  (unsigned long long)c.gap_ticks,
                  f.c_str(), st.shutdown_sent ? "sent" : "NOT sent");
    o += b;
    std::snprintf(b, sizeof b,
                  "  supervisor: E2E sensor %s, reference %s; %llu escalation trips (seen: %s); "
                  "%llu two-sender frames\n",
                  e2e_state_name(c.sensor_e2e_state), e2e_state_name(c.reference_e2e_state),
                  (unsigned long long)c.escalation_trips, joined(escalation_names(c.escalation_ever)).c_str(),
                  (unsigned long long)c.sender_conflicts);
    o += b;
    if (x.secured) {
      std::snprintf(b, sizeof b,
                    "  SecOC: %llu frames authenticated; refused %llu bad MAC, %llu replayed, %llu unpaired\n",
                    (unsigned long long)c.secoc_authenticated, (unsigned long long)c.secoc_bad_mac,
                    (unsigned long long)c.secoc_replayed, (unsigned long long)c.secoc_unpaired);
      o += b;
    }
  }
  if (x.plant) {
    std::snprintf(b, sizeof b,
                  "  plant: %llu periods, %llu with valves dropped (no fresh command), %llu skipped "
                  "(catch-up capped at %d per tick)\n",
                  (unsigned long long)x.plant->periods, (unsigned long long)x.plant->stale_periods,
                  (unsigned long long)x.plant->skipped_periods, kMaxCatchUpPeriods);
    o += b;
    if (x.secured) {
      std::snprintf(b, sizeof b, "  SecOC: %llu commands authenticated, %llu refused\n",
                    (unsigned long long)x.plant->secoc_authenticated, (unsigned long long)x.plant->secoc_refused);
      o += b;
    }
  }
  return o;
}

// The simulated actuator's summary: one text line and a "sim" object in the JSON.
std::string sim_text(const SimStats& s) {
  char b[320];
  std::snprintf(b, sizeof b,
                "  sim: %llu plant periods (%llu caught up), %llu sensor / %llu reference frames in, "
                "|x1 - ref| mean %.3f mm, max %.3f mm\n",
                (unsigned long long)s.plant_steps, (unsigned long long)s.catch_up_steps,
                (unsigned long long)s.sensor_frames, (unsigned long long)s.reference_frames,
                s.mean_abs_err() * 1e3, s.max_abs_err * 1e3);
  return b;
}
Json sim_json(const SimStats& s) {
  return {{"plant_periods", s.plant_steps},       {"catch_up_periods", s.catch_up_steps},
          {"sensor_frames", s.sensor_frames},     {"reference_frames", s.reference_frames},
          {"rx_dropped", s.rx_dropped},           {"mean_abs_err_mm", val(s.mean_abs_err() * 1e3)},
          {"max_abs_err_mm", val(s.max_abs_err * 1e3)}};
}

// The lateness histogram as {"bin": count}, bin = whole microseconds (cyclictest's binning),
// "10000" = 10 ms or more. LatencyStats keeps its bins private, so they are recovered through
// its public quantile: the j-th smallest of n samples lies in the bin whose upper edge is
// quantile_us((j - 0.5) / n). End of run only (the scan is O(samples x bin)).
Json histogram_json(const rt::LatencyStats& l) {
  Json o = Json::object();
  const std::uint64_t n = l.count();
  double edge = 0.0;
  std::uint64_t run = 0;
  auto flush = [&] {
    if (run > 0) o[std::to_string((long long)(edge - 1.0))] = run;
  };
  for (std::uint64_t j = 1; j <= n; ++j) {
    const double e = l.quantile_us((double(j) - 0.5) / double(n));
    if (e != edge) {
      flush();
      edge = e;
      run = 0;
    }
    ++run;
  }
  flush();
  return o;
}

}  // namespace clutchctl::runtime
