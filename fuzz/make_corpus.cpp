// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/), built by fuzz/
// make_corpus.sh: valid frames from the encoders (both directions of each frame target) and
// a few controller-node programs of plausible periods. Seeds are small and deterministic, so
// regenerating them gives the same files.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "can/frames.hpp"

using namespace clutchctl::can;
using Bytes = std::vector<std::uint8_t>;

namespace {

std::string root;

void write(const std::string& target, int n, const Bytes& b) {
  const std::string path = root + "/" + target + "/seed_" + std::to_string(n);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(b.data(), 1, b.size(), f) != b.size() || std::fclose(f) != 0) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

template <class F> Bytes decode_seed(const F& f) {  // direction 0: dlc, then the bytes
  Bytes b{0, kDlc, 0, 0, 0, 0, 0, 0, 0, 0};
  encode(f, b.data() + 2);
  return b;
}
void put_u16(Bytes& b, unsigned v) { b.push_back(v & 0xFF); b.push_back((v >> 8) & 0xFF); }
void put_double(Bytes& b, double v) {
  std::uint8_t r[8];
  std::memcpy(r, &v, 8);
  b.insert(b.end(), r, r + 8);
}
unsigned in_range(double v, double lo, double hi) {  // the inverse of fuzz::Input::in_range
  return static_cast<unsigned>((v - lo) / (hi - lo) * 65535.0 + 0.5);
}

// A controller-node program: configuration bytes, start time, then `periods` periods of a
// sensor frame (the clutch at x1, pressure p) and a reference frame every 10th period.
// skip 0xE0..0xEF: each sensor frame is followed by a forger's (counter + 1, other position).
// secoc: the start time's top bit, SecOC on (each frame with its genuine authentication frame).
Bytes node_seed(std::uint8_t c0, std::uint8_t c1, double x_ref, int periods, std::uint8_t skip = 0,
                bool secoc = false) {
  Bytes b{c0, c1, 0, 0, 0, static_cast<std::uint8_t>(secoc ? 0x80 : 0)};
  for (int n = 0; n < periods; ++n) {
    const bool ref = n % 10 == 0;
    b.push_back(ref ? 0x03 : 0x01);
    b.push_back(skip);  // 0: the counter does not skip; 0xE0: a forger's frame follows
    const double x1 = 1e-3 + 1e-5 * n, p = 1.2e5 + 200.0 * n;
    put_u16(b, in_range(x1, -3e-3, 30e-3));
    put_u16(b, in_range(p, 0.5e5, 12e5));
    if (ref) {
      b.push_back(1);  // enable, keep the type
      put_u16(b, in_range(x_ref, -2e-3, 28e-3));
    }
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_corpus <corpus dir>\n");
    return 2;
  }
  root = argv[1];

  write("fuzz_sensor", 0, decode_seed(SensorFrame{5e-3, 3e5, 0}));
  write("fuzz_sensor", 1, decode_seed(SensorFrame{0.0, 1.095e5, 14}));
  Bytes s{1};
  put_double(s, 12e-3);
  put_double(s, 6.5e5);
  s.push_back(7);
  write("fuzz_sensor", 2, s);

  write("fuzz_valve_cmd", 0, decode_seed(ValveCmdFrame{true, false, 3}));
  write("fuzz_valve_cmd", 1, decode_seed(ValveCmdFrame{false, true, 14}));
  write("fuzz_valve_cmd", 2, Bytes{1, 1, 1, 9});  // encode both open: sent as both closed

  write("fuzz_reference", 0, decode_seed(ReferenceFrame{10e-3, true, TypeCode::Combined, 1}));
  write("fuzz_reference", 1, decode_seed(ReferenceFrame{0.0, false, TypeCode::Unspecified, 0}));
  Bytes r{1};
  put_double(r, 20e-3);
  r.insert(r.end(), {1, 4, 5});
  write("fuzz_reference", 2, r);

  StatusFrame st;
  st.law = LawCode::Global;
  st.enabled = true;
  st.controller_type = TypeCode::Robust;
  st.faults = fault::kSensorTimeout | fault::kOverrun;
  st.max_lateness_s = 120e-6;
  st.counter = 4;
  write("fuzz_status", 0, decode_seed(st));
  write("fuzz_status", 1, decode_seed(StatusFrame{}));
  Bytes sf{1, 1, 7, 3, 1, 0, 0x81, 0, 2};
  put_double(sf, 50e-6);
  sf.insert(sf.end(), {1, 0, 6});
  write("fuzz_status", 2, sf);

  LoadEstimateFrame le;
  le.mode = RobustModeCode::Hold;
  le.updates = 3;
  le.Kl_n = 800.0;
  le.Ml_n_per_m = 20000.0;
  le.Ll_per_m = 100.0;
  le.Fc_n = 40.0;
  le.p_eq_std_pa = 2000.0;
  le.counter = 2;
  write("fuzz_load_estimate", 0, decode_seed(le));
  write("fuzz_load_estimate", 1, decode_seed(LoadEstimateFrame{}));

  SupervisorFrame sup;
  sup.sensor_e2e_state = 2;
  sup.reference_e2e_state = 1;
  sup.sensor_ok = 20;
  sup.reference_ok = 4;
  sup.counter = 5;
  write("fuzz_supervisor", 0, decode_seed(sup));
  sup.sensor_e2e_state = 3;
  sup.escalation = escalation::kSensorWindow | escalation::kSensorSenders;
  sup.sensor_errors = 3;
  Bytes sp = decode_seed(sup);
  sp[0] = 2;  // AUTOSAR profile 1 CRC
  encode(sup, sp.data() + 2, E2EProfile::AutosarP1);
  write("fuzz_supervisor", 1, sp);

  // Valveset 1 / 2, controller III (c0: bit 0 valveset, then type - 1), Hold / Exhaust.
  write("fuzz_controller_node", 0, node_seed(0x04, 0x00, 10e-3, 60));
  write("fuzz_controller_node", 1, node_seed(0x05, 0x01, 15e-3, 60));
  write("fuzz_controller_node", 2, node_seed(0x06, 0x10, 8e-3, 60));  // IV, valveset 1
  write("fuzz_controller_node", 3, node_seed(0x09, 0x00, 12e-3, 60));  // PID, valveset 2
  write("fuzz_controller_node", 4, node_seed(0x84, 0x00, 10e-3, 60));  // III, profile 1 CRC
  write("fuzz_controller_node", 5, node_seed(0x04, 0x00, 10e-3, 60, 0xE0));  // a genuine + 1 forger
  write("fuzz_controller_node", 6, node_seed(0x04, 0x00, 10e-3, 60, 0, true));     // III with SecOC
  write("fuzz_controller_node", 7, node_seed(0x04, 0x00, 10e-3, 60, 0xE0, true));  // SecOC, a forger
  return 0;
}
