// The XCP slave (node/xcp.hpp) against a minimal master in the test: the session commands,
// upload and download, safe calibration writes, DAQ lists on the 1 ms tick, the A2L, and a tick
// path that allocates nothing.
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "node/a2l.hpp"
#include "node/xcp.hpp"
#include "node_helpers.hpp"

using namespace helpers;
using namespace clutchctl::node::xcp;

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes le32(std::uint32_t v) { return {std::uint8_t(v), std::uint8_t(v >> 8), std::uint8_t(v >> 16), std::uint8_t(v >> 24)}; }
Bytes cat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The closed loop through the nodes with the slave beside the controller node, in the runner's
// order: frames, service between ticks, tick, sample.
struct Rig {
  Bench bench{default_config(), plant_config()};
  XcpSlave slave{bench.ctrl};
  Out out;
  std::vector<TxFrame> daq;  // DTO frames sample() sent
  bool keep_daq = true;

  Rig() { bench.record = false; }

  // One command, answered at the next service(); the response frames.
  std::vector<TxFrame> request(const Bytes& c) {
    CHECK(slave.on_frame(kCroId, c.data(), std::uint8_t(c.size())));
    out.clear();
    slave.service(out);
    return {out.frame.begin(), out.frame.begin() + out.n};
  }
  TxFrame one(const Bytes& c) {
    const auto r = request(c);
    CHECK(r.size() == 1);
    return r.empty() ? TxFrame{} : r[0];
  }
  bool positive(const Bytes& c) { return one(c).data[0] == 0xFF; }
  std::uint8_t error_code(const Bytes& c) {
    const TxFrame f = one(c);
    CHECK(f.data[0] == 0xFE);
    return f.data[1];
  }
  void step(int n = 1, double ref = 10e-3) {
    for (int i = 0; i < n; ++i) {
      out.clear();
      slave.service(out);
      const ControllerTick t = bench.step(ref);
      out.clear();
      slave.sample(t, out);
      if (keep_daq) daq.insert(daq.end(), out.frame.begin(), out.frame.begin() + out.n);
    }
  }
  const ParamInfo& param(const std::string& name) {
    for (const ParamInfo& p : slave.params())
      if (p.name == name) return p;
    CHECK(false);
    return slave.params().front();
  }
  // SET_MTA then DOWNLOAD in pieces of at most 6 bytes (MAX_CTO 8); the last response.
  TxFrame write_double(std::uint32_t addr, double v) {
    Bytes b(8);
    std::memcpy(b.data(), &v, 8);
    CHECK(positive(cat({0xF6, 0, 0, 0}, le32(addr))));
    CHECK(positive(cat({0xF0, 6}, Bytes(b.begin(), b.begin() + 6))));
    return one(cat({0xF0, 2}, Bytes(b.begin() + 6, b.end())));
  }
  double read_double(std::uint32_t addr) {
    CHECK(positive(cat({0xF6, 0, 0, 0}, le32(addr))));
    const auto r = request({0xF5, 8});
    CHECK(r.size() == 2);  // slave block mode: 7 + 1 bytes
    std::uint8_t b[8] = {};
    if (r.size() == 2) {
      std::memcpy(b, r[0].data + 1, 7);
      b[7] = r[1].data[1];
    }
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }
  void connect() { CHECK(positive({0xFF, 0})); }
};

std::uint32_t sig_addr(const char* name) {
  for (const SignalInfo& s : signals())
    if (std::string(s.name) == name) return s.address;
  CHECK(false);
  return 0;
}

// DAQ list 0: ODT 0 = x1, supply, exhaust; ODT 1 = p; ODT 2 = tick (7 payload bytes per frame).
void setup_daq(Rig& r, std::uint8_t prescaler = 1) {
  CHECK(r.positive({0xD6}));
  CHECK(r.positive({0xD5, 0, 1, 0}));
  CHECK(r.positive({0xD4, 0, 0, 0, 3}));
  CHECK(r.positive({0xD3, 0, 0, 0, 0, 3}));
  CHECK(r.positive({0xD3, 0, 0, 0, 1, 1}));
  CHECK(r.positive({0xD3, 0, 0, 0, 2, 1}));
  CHECK(r.positive({0xE2, 0, 0, 0, 0, 0}));
  CHECK(r.positive(cat({0xE1, 0xFF, 4, 0}, le32(sig_addr("x1")))));
  CHECK(r.positive(cat({0xE1, 0xFF, 1, 0}, le32(sig_addr("supply")))));
  CHECK(r.positive(cat({0xE1, 0xFF, 1, 0}, le32(sig_addr("exhaust")))));
  CHECK(r.positive({0xE2, 0, 0, 0, 1, 0}));
  CHECK(r.positive(cat({0xE1, 0xFF, 4, 0}, le32(sig_addr("p")))));
  CHECK(r.positive({0xE2, 0, 0, 0, 2, 0}));
  CHECK(r.positive(cat({0xE1, 0xFF, 4, 0}, le32(sig_addr("tick")))));
  CHECK(r.positive({0xE0, 0x00, 0, 0, 0, 0, prescaler, 0}));
  const TxFrame sel = r.one({0xDE, 2, 0, 0});
  CHECK(sel.data[0] == 0xFF && sel.data[1] == 0);  // FIRST_PID
  CHECK(r.positive({0xDD, 1}));
}

}  // namespace

TEST_CASE("session: silent until CONNECT; CONNECT, GET_STATUS, GET_COMM_MODE_INFO, unknown, DISCONNECT") {
  Rig r;
  CHECK(r.request({0xFD}).empty());  // not connected: no answer
  const TxFrame c = r.one({0xFF, 0});
  CHECK(c.id == kDtoId && c.dlc == 8);
  CHECK(c.data[0] == 0xFF && c.data[1] == 0x05 && c.data[2] == 0xC0 && c.data[3] == 8 && c.data[4] == 8);
  // MAX_DTO's high byte (Intel), then the protocol layer and the CAN transport layer versions,
  // both 1 (ASAM XCP 1.x: what a master checks before it goes on).
  CHECK(c.data[5] == 0 && c.data[6] == 1 && c.data[7] == 1);
  const TxFrame s = r.one({0xFD});
  CHECK(s.data[0] == 0xFF && s.data[1] == 0);
  CHECK(r.positive({0xFB}));
  CHECK(r.error_code({0x42}) == 0x20);
  CHECK(r.error_code({0xFC}) == 0x00);  // SYNCH
  CHECK(!r.slave.on_frame(0x100, c.data, 8));  // not the CRO
  CHECK(r.positive({0xFE}));
  CHECK(!r.slave.connected());
}

TEST_CASE("upload: SHORT_UPLOAD of a signal, SET_MTA + UPLOAD of every parameter as the node runs it") {
  Rig r;
  r.connect();
  r.step(50);
  const TxFrame f = r.one(cat({0xF4, 4, 0, 0}, le32(sig_addr("x1"))));
  float x1;
  std::memcpy(&x1, f.data + 1, 4);
  CHECK(x1 == float(r.bench.ctrl.sample().x1_m));
  CHECK(x1 > 0.0f);
  const auto& cp = r.bench.ctrl.config().controller;
  CHECK(r.read_double(r.param("gains.k").address) == cp.gains.k);
  CHECK(r.read_double(r.param("period").address) == cp.period);
  CHECK(r.read_double(r.param("model.A").address) == cp.model.A);
  for (const ParamInfo& p : r.slave.params()) {  // every parameter is readable
    CHECK(r.positive(cat({0xF6, 0, 0, 0}, le32(p.address))));
    const auto resp = r.request({0xF5, std::uint8_t(type_size(p.type))});
    CHECK(resp.size() == (type_size(p.type) > 7 ? 2u : 1u) && resp[0].data[0] == 0xFF);
  }
  CHECK(r.error_code(cat({0xF4, 4, 0, 0}, le32(0x1234))) == 0x24);  // unmapped
}

TEST_CASE("download: a live gain takes effect between ticks, logged; out of range, unsafe, read-only refused") {
  Rig r;
  r.connect();
  r.step(5);
  const ParamInfo& k = r.param("gains.k");
  CHECK(k.live);
  const double k0 = r.bench.ctrl.config().controller.gains.k;
  // The first 6 bytes only stage the write: the node runs the old value.
  double v = 2 * k0;
  Bytes b(8);
  std::memcpy(b.data(), &v, 8);
  CHECK(r.positive(cat({0xF6, 0, 0, 0}, le32(k.address))));
  CHECK(r.positive(cat({0xF0, 6}, Bytes(b.begin(), b.begin() + 6))));
  CHECK(r.bench.ctrl.config().controller.gains.k == k0);
  CHECK(r.positive(cat({0xF0, 2}, Bytes(b.begin() + 6, b.end()))));
  CHECK(r.bench.ctrl.config().controller.gains.k == 2 * k0);
  CHECK(r.read_double(k.address) == 2 * k0);
  CalWrite w;
  CHECK(r.slave.pop_write(w));
  CHECK(r.slave.params()[std::size_t(w.param)].name == "gains.k" && w.before == k0 && w.after == 2 * k0);
  CHECK(w.tick == 5);
  CHECK(!r.slave.pop_write(w));

  // Outside the registry's limits (k positive): refused, nothing changes, nothing logged.
  CHECK(r.write_double(k.address, -1.0).data[1] == 0x22);
  CHECK(r.bench.ctrl.config().controller.gains.k == 2 * k0);
  CHECK(!r.slave.pop_write(w));
  // Between fields: x1_meas_min above x1_meas_max.
  CHECK(r.write_double(r.param("x1_meas_min").address, 50e-3).data[1] == 0x22);
  // Not safe live: the tick period, the model; the type (a byte); a signal.
  CHECK(r.positive(cat({0xF6, 0, 0, 0}, le32(r.param("period").address))));
  CHECK(r.error_code({0xF0, 6, 0, 0, 0, 0, 0, 0}) == 0x23);
  CHECK(!r.param("period").live && !r.param("model.A").live && !r.param("type").live);
  CHECK(r.positive(cat({0xF6, 0, 0, 0}, le32(r.param("type").address))));
  CHECK(r.error_code({0xF0, 1, 1}) == 0x23);
  CHECK(r.positive(cat({0xF6, 0, 0, 0}, le32(sig_addr("x1")))));
  CHECK(r.error_code({0xF0, 4, 0, 0, 0, 0}) == 0x23);
  CHECK(r.slave.stats().writes_accepted == 1);
}

TEST_CASE("download: a changed gain changes what the loop does") {
  // alpha2 weighs law II, which makes this 10 mm step (the local law's k acts only near rest).
  Rig a, b;
  b.connect();
  const std::uint32_t addr = b.param("gains.alpha2").address;
  CHECK(b.write_double(addr, 5 * b.read_double(addr)).data[0] == 0xFF);
  int differ = 0;
  for (int i = 0; i < 300; ++i) {
    a.step();
    b.step();
    const Signals &sa = a.slave.signals_now(), &sb = b.slave.signals_now();
    differ += sa.x1 != sb.x1 || sa.supply != sb.supply || sa.exhaust != sb.exhaust;
  }
  CHECK(differ > 0);
}

TEST_CASE("DAQ: a list of x1, p and the valves at 1 ms: one sample per tick, none lost, stop ends it") {
  Rig r;
  r.connect();
  setup_daq(r);
  CHECK(r.slave.daq_running());
  CHECK(r.one({0xFD}).data[1] == 0x40);
  r.step(1000);
  CHECK(r.daq.size() == 3000);
  std::uint32_t prev = 0;
  int consecutive = 0;
  for (std::size_t i = 0; i + 2 < r.daq.size(); i += 3) {
    CHECK(r.daq[i].data[0] == 0 && r.daq[i + 1].data[0] == 1 && r.daq[i + 2].data[0] == 2);
    CHECK(r.daq[i].dlc == 7 && r.daq[i + 1].dlc == 5 && r.daq[i + 2].dlc == 5);
    std::uint32_t tick;
    std::memcpy(&tick, r.daq[i + 2].data + 1, 4);
    if (i > 0) consecutive += tick == prev + 1;
    prev = tick;
  }
  CHECK(consecutive == 999);
  float p;
  std::memcpy(&p, r.daq[r.daq.size() - 2].data + 1, 4);
  CHECK(p == float(r.bench.ctrl.sample().p_pa));
  CHECK(r.positive({0xDD, 0}));
  r.daq.clear();
  r.step(10);
  CHECK(r.daq.empty());
}

TEST_CASE("DAQ: prescaler, sequence and pool errors") {
  Rig r;
  r.connect();
  setup_daq(r, 10);
  r.step(1000);
  CHECK(r.daq.size() == 300);
  CHECK(r.error_code({0xD6}) == 0x11);  // FREE_DAQ while running
  CHECK(r.positive({0xDE, 0, 0, 0}));   // stop list 0
  CHECK(r.positive({0xD6}));
  CHECK(r.error_code({0xD4, 0, 0, 0, 1}) == 0x29);  // ALLOC_ODT before ALLOC_DAQ
  CHECK(r.error_code({0xD5, 0, 9, 0}) == 0x30);     // more lists than the pool
  CHECK(r.positive({0xD5, 0, 1, 0}));
  CHECK(r.error_code({0xD4, 0, 0, 0, 9}) == 0x30);  // more ODTs than the pool
  CHECK(r.positive({0xD4, 0, 0, 0, 1}));
  CHECK(r.positive({0xD3, 0, 0, 0, 0, 1}));
  CHECK(r.error_code({0xDE, 1, 0, 0}) == 0x2A);     // an entry never written
  CHECK(r.error_code(cat({0xE1, 0xFF, 4, 0}, le32(0x99))) == 0x29);  // no DAQ pointer
  CHECK(r.positive({0xE2, 0, 0, 0, 0, 0}));
  CHECK(r.error_code(cat({0xE1, 0xFF, 4, 0}, le32(0x99))) == 0x24);  // unmapped address
  CHECK(r.error_code({0xE0, 0x10, 0, 0, 0, 0, 1, 0}) == 0x27);        // timestamps asked
}

TEST_CASE("DAQ: the pools' edges: the whole list pool allocates, an ODT one byte past a frame is refused") {
  // Killed two mutation survivors (docs/TESTING.md): ALLOC_DAQ refusing exactly kMaxDaqLists
  // lists, and the ODT's byte count going down instead of up (so no ODT was ever too long).
  Rig r;
  r.connect();
  CHECK(r.positive({0xD6}));
  CHECK(r.error_code({0xD5, 0, std::uint8_t(kMaxDaqLists + 1), 0}) == 0x30);  // one list past the pool
  CHECK(r.positive({0xD5, 0, std::uint8_t(kMaxDaqLists), 0}));                // the whole pool
  CHECK(r.positive({0xD4, 0, 0, 0, 1}));
  CHECK(r.positive({0xD3, 0, 0, 0, 0, 2}));
  CHECK(r.positive({0xE2, 0, 0, 0, 0, 0}));
  CHECK(r.positive(cat({0xE1, 0xFF, 4, 0}, le32(sig_addr("x1")))));
  CHECK(r.positive(cat({0xE1, 0xFF, 4, 0}, le32(sig_addr("p")))));  // PID + 8 bytes: 9 > MAX_DTO
  CHECK(r.positive({0xE0, 0x00, 0, 0, 0, 0, 1, 0}));
  CHECK(r.error_code({0xDE, 2, 0, 0}) == 0x2A);  // DAQ_CONFIG: the ODT does not fit its frame
  CHECK(r.error_code({0xDE, 1, 0, 0}) == 0x2A);
}

TEST_CASE("the tick path allocates nothing: service and sample with DAQ running, a write accepted") {
  Rig r;
  r.connect();
  setup_daq(r);
  r.step(20);
  const std::uint32_t k = r.param("gains.k").address;
  r.keep_daq = false;
  const long before = alloc_counter::count();
  r.step(2000);
  CHECK(alloc_counter::count() - before == 0);
  // A write through on_frame/service, as the runner makes it (no vectors of the test's own).
  double v = 300.0;
  std::uint8_t b[8];
  std::memcpy(b, &v, 8);
  const std::uint8_t mta[8] = {0xF6, 0, 0, 0, std::uint8_t(k), std::uint8_t(k >> 8), std::uint8_t(k >> 16), std::uint8_t(k >> 24)};
  const std::uint8_t d1[8] = {0xF0, 6, b[0], b[1], b[2], b[3], b[4], b[5]};
  const std::uint8_t d2[4] = {0xF0, 2, b[6], b[7]};
  const long before_write = alloc_counter::count();
  r.slave.on_frame(kCroId, mta, 8);
  r.slave.on_frame(kCroId, d1, 8);
  r.slave.on_frame(kCroId, d2, 4);
  r.step(3);
  CHECK(alloc_counter::count() - before_write == 0);
  CHECK(r.bench.ctrl.config().controller.gains.k == 300.0);
}

TEST_CASE("A2L: every parameter a CHARACTERISTIC, every signal a MEASUREMENT, the CAN IDs") {
  Rig r;
  const std::string a = a2l_text(r.slave, A2lOptions{"clutchctl", "clutchd", "test", 1000000});
  for (const ParamInfo& p : r.slave.params()) CHECK(a.find("/begin CHARACTERISTIC " + p.name + " ") != std::string::npos);
  for (const SignalInfo& s : signals()) CHECK(a.find("/begin MEASUREMENT " + std::string(s.name) + " ") != std::string::npos);
  CHECK(a.find("CAN_ID_MASTER 0x7F0") != std::string::npos && a.find("CAN_ID_SLAVE 0x7F1") != std::string::npos);
  CHECK(r.slave.params().size() > 40);
}

int main() { return check::run_all(); }

TEST_CASE("DAQ: SET_DAQ_PTR's entry is its byte 5: entries written in any order, one past the ODT refused") {
  Rig r;
  r.connect();
  CHECK(r.positive({0xD6}));
  CHECK(r.positive({0xD5, 0, 1, 0}));
  CHECK(r.positive({0xD4, 0, 0, 0, 1}));
  CHECK(r.positive({0xD3, 0, 0, 0, 0, 2}));            // ODT 0: two entries
  CHECK(r.error_code({0xE2, 0, 0, 0, 0, 2}) == 0x22);  // entry 2 of 2: OUT_OF_RANGE
  CHECK(r.positive({0xE2, 0, 0, 0, 0, 1}));            // entry 1 first: the supply valve
  CHECK(r.positive(cat({0xE1, 0xFF, 1, 0}, le32(sig_addr("supply")))));
  CHECK(r.positive({0xE2, 0, 0, 0, 0, 0}));            // then entry 0: x1
  CHECK(r.positive(cat({0xE1, 0xFF, 4, 0}, le32(sig_addr("x1")))));
  CHECK(r.positive({0xE0, 0x00, 0, 0, 0, 0, 1, 0}));
  CHECK(r.positive({0xDE, 2, 0, 0}));
  CHECK(r.positive({0xDD, 1}));
  r.step(3);
  CHECK(r.daq.size() == 3);
  if (!r.daq.empty()) {
    const TxFrame& f = r.daq.back();
    float x1;
    std::memcpy(&x1, f.data + 1, 4);
    CHECK(f.dlc == 6 && x1 == float(r.bench.ctrl.sample().x1_m));  // x1 first, then the valve
    CHECK(f.data[5] == r.slave.signals_now().supply);
  }
}

TEST_CASE("DAQ: sample() adds its frames after those already in Out, never past its capacity") {
  Rig r;
  r.connect();
  setup_daq(r);  // three DTO frames a tick
  const int cap = int(r.out.frame.size());
  for (const int filled : {cap, cap - 1, cap - 3}) {
    r.out.clear();
    r.slave.service(r.out);
    const ControllerTick t = r.bench.step(10e-3);
    Out o;
    o.n = filled;
    r.slave.sample(t, o);
    CHECK(o.n == std::min(filled + 3, cap));
    if (filled < cap) CHECK(o.frame[std::size_t(filled)].data[0] == 0);  // ODT 0 first
  }
}
