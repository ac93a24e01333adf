// SecOC (docs/SAFETY.md, "SecOC"): CMAC-AES-128 against RFC 4493's vectors through our wrapper,
// no allocation per MAC, the freshness rules (replay, window, start reference), and the two
// nodes with a key: forged, replayed, truncated and unpaired frames refused and counted, the
// closed loop identical to the unauthenticated one, the key file's permission check.
#include <openssl/crypto.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "alloc_counter.hpp"
#include "can/secoc_openssl.hpp"
#include "check.hpp"
#include "node_helpers.hpp"

using namespace clutchctl;
using namespace clutchctl::can::secoc;
using helpers::kMs;
using clutchctl::node::TxFrame;

namespace {

// Every allocation OpenSSL makes (it does not use operator new).
std::atomic<long> g_ssl_allocs{0};
void* ssl_malloc(std::size_t n, const char*, int) { ++g_ssl_allocs; return std::malloc(n); }
void* ssl_realloc(void* p, std::size_t n, const char*, int) { ++g_ssl_allocs; return std::realloc(p, n); }
void ssl_free(void* p, const char*, int) { std::free(p); }

std::string hex(const std::uint8_t* p, std::size_t n) {
  std::string s;
  char b[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", p[i]);
    s += b;
  }
  return s;
}
std::size_t unhex(const char* h, std::uint8_t* out) {
  std::size_t n = 0;
  for (; h[0] && h[1]; h += 2) out[n++] = static_cast<std::uint8_t>(std::strtoul(std::string(h, 2).c_str(), nullptr, 16));
  return n;
}

const Key kRfcKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6, 0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
const Key kOtherKey = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};

TxFrame sensor_frame(std::uint8_t counter, double x1 = 5e-3, double p = 3e5) {
  TxFrame f;
  f.id = can::kSensorId;
  can::encode(can::SensorFrame{x1, p, counter}, f.data);
  return f;
}

}  // namespace

// RFC 4493 section 4: the four examples (empty, 16, 40 and 64 bytes of the NIST message).
TEST_CASE("CMAC-AES-128 gives RFC 4493's tags") {
  const char* msg =
      "6bc1bee22e409f96e93d7e117393172aae2d8a571e03ac9c9eb76fac45af8e5130c81c46a35ce411e5fbc1191a0a52ef"
      "f69f2445df4f9b17ad2b417be66c3710";
  const struct { std::size_t len; const char* tag; } cases[] = {
      {0, "bb1d6929e95937287fa37d129b756746"},
      {16, "070a16b46b4d4144f79bdd9dd04a287c"},
      {40, "dfa66747de9ae63030ca32611497c827"},
      {64, "51f0bebf7e3b9d92fc49741779363cfe"}};
  std::uint8_t m[64];
  CHECK(unhex(msg, m) == 64);
  CmacAes128 mac(kRfcKey);
  for (const auto& c : cases) {
    std::uint8_t t[kTagBytes];
    CHECK(mac.tag(m, c.len, t));
    CHECK(hex(t, kTagBytes) == c.tag);
  }
  // Keyed once, used many times: the same tag again (the re-initialisation keeps the key).
  std::uint8_t a[kTagBytes], b[kTagBytes];
  CHECK(mac.tag(m, 40, a) && mac.tag(m, 16, b) && mac.tag(m, 40, b));
  CHECK(std::memcmp(a, b, kTagBytes) == 0);
}

TEST_CASE("a MAC on the keyed context allocates nothing (OpenSSL's and C++'s allocators counted)") {
  CmacAes128 mac(kRfcKey);
  std::uint8_t m[kMessageBytes] = {1, 2, 3};
  std::uint8_t t[kTagBytes];
  CHECK(mac.tag(m, sizeof m, t));  // warm
  const long ssl0 = g_ssl_allocs.load(), new0 = alloc_counter::count();
  bool ok = true;
  for (int i = 0; i < 10000; ++i) ok = mac.tag(m, sizeof m, t) && ok;
  CHECK(ok);
  CHECK(g_ssl_allocs.load() == ssl0);
  CHECK(alloc_counter::count() == new0);
  CHECK(g_ssl_allocs.load() > 0);  // the counter does see OpenSSL (the context's set-up)
}

TEST_CASE("the authenticated message is Data ID, the data frame, the freshness value, big endian") {
  const std::uint8_t d[8] = {0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17};
  std::uint8_t m[kMessageBytes];
  CHECK(message(0xC100, d, 8, 0x0102030405060708ull, m) == kMessageBytes);
  CHECK(hex(m, sizeof m) == "c10010111213141516170102030405060708");
  // A shorter PDU goes in at its own length (the MAC covers the DLC); above 8 counts as 8.
  std::uint8_t s[kMessageBytes];
  CHECK(message(0xC100, d, 3, 0x0102030405060708ull, s) == 13);
  CHECK(hex(s, 13) == "c1001011120102030405060708");
  CHECK(message(0xC100, d, 15, 0x0102030405060708ull, s) == kMessageBytes);
  CHECK(std::memcmp(s, m, kMessageBytes) == 0);
  // The authentication frame: freshness low 32 bits little endian, then the tag's first 4 bytes.
  CmacAes128 mac(kRfcKey);
  std::uint8_t a[8], t[kTagBytes];
  CHECK(sign(mac, 0xC100, d, 8, 0x0102030405060708ull, a));
  CHECK(mac.tag(m, sizeof m, t));
  CHECK(a[0] == 0x08 && a[1] == 0x07 && a[2] == 0x06 && a[3] == 0x05);
  CHECK(std::memcmp(a + 4, t, 4) == 0);
}

TEST_CASE("freshness reconstruction: the smallest value above the reference with the sent low bits") {
  CHECK(reconstruct(0, 1) == 1);
  CHECK(reconstruct(5, 6) == 6);
  CHECK(reconstruct(5, 5) == (1ull << 32) + 5);  // the reference itself: one wrap up
  CHECK(reconstruct(5, 4) == (1ull << 32) + 4);
  CHECK(reconstruct(0xFFFFFFF0ull, 0x10) == 0x100000010ull);  // across the 32-bit wrap
  CHECK(reconstruct(0x1234FFFFFFFFull, 0) == 0x123500000000ull);
}

TEST_CASE("receiver: genuine frames pass, forged, replayed, truncated and unpaired ones do not") {
  CmacAes128 mac(kRfcKey), wrong(kOtherKey);
  Sender tx(1000);
  Receiver rx(can::kSensorDataId, 0);
  std::uint8_t a[8], out[8], out_dlc = 0;
  auto send = [&](const TxFrame& f, std::uint8_t* auth) { CHECK(tx.sign(mac, can::kSensorDataId, f.data, f.dlc, auth)); };

  TxFrame f = sensor_frame(0);
  send(f, a);
  rx.hold(f.data, 8);
  CHECK(rx.verify(mac, a, 8, out, out_dlc) == Verdict::Ok);
  CHECK(std::memcmp(out, f.data, 8) == 0 && out_dlc == 8);
  CHECK(rx.freshness() == 1000);

  // The same pair again: a recorded frame replayed.
  rx.hold(f.data, 8);
  CHECK(rx.verify(mac, a, 8, out, out_dlc) == Verdict::Replayed);
  // A new data frame with the old authentication frame: the MAC does not cover it.
  TxFrame g = sensor_frame(1, 25e-3);
  rx.hold(g.data, 8);
  CHECK(rx.verify(mac, a, 8, out, out_dlc) == Verdict::BadMac);
  // Signed with another key (a forger's), or one bit of data, freshness or MAC flipped.
  std::uint8_t fa[8];
  CHECK(sign(wrong, can::kSensorDataId, g.data, 8, tx.next(), fa));
  rx.hold(g.data, 8);
  CHECK(rx.verify(mac, fa, 8, out, out_dlc) == Verdict::BadMac);
  for (int bit = 0; bit < 64; ++bit) {
    std::uint8_t b[8];
    CHECK(sign(mac, can::kSensorDataId, g.data, 8, tx.next(), b));
    b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] ^ (1u << (bit % 8)));
    rx.hold(g.data, 8);
    CHECK(rx.verify(mac, b, 8, out, out_dlc) != Verdict::Ok);
  }
  std::uint8_t good[8];
  CHECK(sign(mac, can::kSensorDataId, g.data, 8, tx.next(), good));
  TxFrame h = g;
  h.data[3] ^= 0x01;
  rx.hold(h.data, 8);
  CHECK(rx.verify(mac, good, 8, out, out_dlc) == Verdict::BadMac);
  // The same frame shortened, its tail bytes zero (a copy that differs only in the DLC): the
  // MAC covers the DLC, so it fails, whatever the dropped bytes were.
  TxFrame z = g;
  std::memset(z.data + 6, 0, 2);
  std::uint8_t zg[8];
  CHECK(sign(mac, can::kSensorDataId, z.data, 8, tx.next(), zg));
  rx.hold(z.data, 6);
  CHECK(rx.verify(mac, zg, 8, out, out_dlc) == Verdict::BadMac);
  // Under another Data ID (a sensor frame's MAC presented on the reference stream).
  Receiver ref_rx(can::kReferenceDataId, 0);
  ref_rx.hold(g.data, 8);
  CHECK(ref_rx.verify(mac, good, 8, out, out_dlc) == Verdict::BadMac);
  // Truncated authentication frame; an authentication frame with no data frame waiting.
  rx.hold(g.data, 8);
  CHECK(rx.verify(mac, good, 4, out, out_dlc) == Verdict::BadDlc);
  CHECK(rx.verify(mac, good, 8, out, out_dlc) == Verdict::Unpaired);
  // The data frame is used up by its verification either way; the genuine pair still passes.
  rx.hold(g.data, 8);
  CHECK(rx.verify(mac, good, 8, out, out_dlc) == Verdict::Ok);
  // A second data frame before the authentication frame: the first is reported dropped.
  CHECK(!rx.hold(g.data, 8));
  CHECK(rx.hold(g.data, 8));
}

TEST_CASE("freshness window: lost frames bridged, older values refused, the start reference") {
  CmacAes128 mac(kRfcKey);
  Receiver rx(can::kValveCmdDataId, 0);
  std::uint8_t d[8] = {0, 1, 2, 3, 4, 5, 6, 7}, a[8], out[8], n = 0;
  auto at = [&](Receiver& r, std::uint64_t fv) {
    CHECK(sign(mac, can::kValveCmdDataId, d, 8, fv, a));
    r.hold(d, 8);
    return r.verify(mac, a, 8, out, n);
  };
  CHECK(at(rx, 10) == Verdict::Ok);
  CHECK(at(rx, 11) == Verdict::Ok);
  CHECK(at(rx, 11) == Verdict::Replayed);   // equal: refused
  CHECK(at(rx, 9) == Verdict::Replayed);    // older: refused
  CHECK(at(rx, 1011) == Verdict::Ok);       // 999 frames lost: bridged
  CHECK(at(rx, 1011 + (1ull << 31)) == Verdict::Ok);  // 2^31 lost: still within the window
  const std::uint64_t last = rx.freshness();
  CHECK(at(rx, last + (1ull << 32) + 1) == Verdict::BadMac);  // a jump beyond 2^32 aliases: never accepted
  CHECK(rx.freshness() == last);
  CHECK(at(rx, last + (1ull << 32)) == Verdict::Ok);  // 2^32 - 1 frames lost: the widest jump bridged
  // A receiver starting at its clock - 2^31 finds a sender near its clock, not one of a
  // recording made 2^32 ms (about 50 days) earlier.
  const std::uint64_t now_ms = 1765000000000ull;
  Receiver fresh(can::kValveCmdDataId, now_ms - (1ull << 31));
  CHECK(at(fresh, now_ms - (1ull << 32) - 5) == Verdict::Replayed);  // found one wrap lower: old
  CHECK(at(fresh, now_ms + 3) == Verdict::Ok);
  Receiver skewed(can::kValveCmdDataId, now_ms - (1ull << 31));
  CHECK(at(skewed, now_ms - 1000000) == Verdict::Ok);  // a sender's clock 17 min behind
}

namespace {
struct SecureBench {  // the lockstep bench of node_helpers.hpp, every frame authenticated
  CmacAes128 mac{kRfcKey};
  node::ControllerNode ctrl;
  node::PlantNode plant;
  Sender tcu_tx{500};
  helpers::Sender tcu;
  std::int64_t now = 0;
  std::uint8_t sensor_counter = 0;  // of the latest genuine sensor frame
  node::TxFrame last_sensor, last_sensor_auth;
  SecureBench(const node::ControllerNodeConfig& c, const node::PlantNodeConfig& p)
      : ctrl(c, mac, 7000, 0), plant(p, mac, 3000, 0) {}
  void feed(const node::TxFrame& f) { ctrl.on_frame(f.id, f.data, f.dlc, now); }
  node::TxFrame auth_of(const node::TxFrame& f, std::uint32_t id, std::uint16_t data_id, Sender& s) {
    node::TxFrame a;
    a.id = id;
    CHECK(s.sign(mac, data_id, f.data, f.dlc, a.data));
    return a;
  }
  node::ControllerTick step(double ref) {
    const node::TxFrame s = plant.tick(now, now == 0 ? 0 : 1);
    node::TxFrame sa;
    CHECK(plant.take_auth(sa));
    node::TxFrame again;
    CHECK(!plant.take_auth(again));  // once per sensor frame
    can::SensorFrame sf;
    can::decode(s.data, 8, sf);
    sensor_counter = sf.counter;
    last_sensor = s;
    last_sensor_auth = sa;
    CHECK(ctrl.on_frame(s.id, s.data, s.dlc, now) == node::RxResult::AuthPending);
    CHECK(ctrl.on_frame(sa.id, sa.data, sa.dlc, now) == node::RxResult::Accepted);
    if ((now / kMs) % 10 == 0) {
      const node::TxFrame r = tcu.reference(ref);
      feed(r);
      feed(auth_of(r, kReferenceAuthId, can::kReferenceDataId, tcu_tx));
    }
    const node::ControllerTick t = ctrl.tick(now);
    CHECK(t.has_valve_auth);
    CHECK(plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, now) == node::RxResult::AuthPending);
    CHECK(plant.on_frame(t.valve_auth.id, t.valve_auth.data, t.valve_auth.dlc, now) == node::RxResult::Accepted);
    now += kMs;
    return t;
  }
};
}  // namespace

TEST_CASE("closed loop with SecOC: the same valve commands as without it, nothing refused") {
  const auto cc = helpers::default_config();
  const auto pc = helpers::plant_config();
  helpers::Bench plain(cc, pc);
  SecureBench sec(cc, pc);
  bool same = true;
  for (int k = 0; k < 1500; ++k) {
    const double ref = k < 700 ? 10e-3 : 4e-3;
    const auto a = plain.step(ref), b = sec.step(ref);
    same = same && a.cmd == b.cmd && std::memcmp(a.valve.data, b.valve.data, 8) == 0;
  }
  CHECK(same);
  CHECK_CLOSE(sec.plant.plant().state()(0), plain.plant.plant().state()(0), 0, 1e-15);
  CHECK(std::fabs(sec.plant.plant().state()(0) - 4e-3) < 0.4e-3);
  CHECK(sec.ctrl.stats().secoc_authenticated == 1500 + 150);
  CHECK(sec.ctrl.stats().sensor_rejected == 0 && sec.ctrl.stats().trips == 0);
  CHECK(sec.plant.stats().secoc_authenticated == 1500 && sec.plant.stats().secoc_refused == 0);
}

TEST_CASE("a forged sender on the sensor ID without the key: refused, counted, never the sample, trips") {
  const auto cc = helpers::default_config();
  SecureBench b(cc, helpers::plant_config());
  for (int k = 0; k < 300; ++k) b.step(10e-3);
  const auto before = b.ctrl.stats();
  CmacAes128 forger_key(kOtherKey);
  Sender forger(b.ctrl.stats().secoc_authenticated + 100000);
  std::uint8_t counter = 0;
  int first_trip = -1;
  for (int k = 0; k < 300; ++k) {
    // After each genuine pair: a frame with a correct CRC and counter (the genuine one + 1,
    // as the forger) claiming the piston at 0 mm, with a MAC under a wrong key.
    b.step(10e-3);
    counter = can::next_counter(b.sensor_counter);
    const node::TxFrame f = sensor_frame(counter, 0.0, 1.2e5);
    CHECK(b.ctrl.on_frame(f.id, f.data, f.dlc, b.now) == node::RxResult::AuthPending);
    node::TxFrame a;
    a.id = kSensorAuthId;
    CHECK(forger.sign(forger_key, can::kSensorDataId, f.data, f.dlc, a.data));
    CHECK(b.ctrl.on_frame(a.id, a.data, a.dlc, b.now) == node::RxResult::Unauthenticated);
    if (first_trip < 0 && b.ctrl.stats().trips > before.trips) first_trip = k;
  }
  const auto& s = b.ctrl.stats();
  CHECK(s.secoc_bad_mac - before.secoc_bad_mac == 300);
  CHECK(s.sensor_rejected - before.sensor_rejected == 300);
  // Each refused authentication frame is an Error in the sensor's E2E window (one between
  // genuine ones: never two in a row, so only the window sees it), which turns Invalid on the
  // third within 20 frames: the supervisor trips on the attack within a few ms.
  CHECK(s.trips > before.trips);
  CHECK(first_trip >= 0 && first_trip <= 3);
  CHECK((s.escalation_ever & can::escalation::kSensorWindow) != 0);
  CHECK(s.sender_conflicts == before.sender_conflicts);  // the forger never reached the sender monitor
  CHECK(b.ctrl.e2e(node::Input::Sensor).state() == node::E2EState::Invalid);
  CHECK(std::fabs(b.plant.plant().state()(0) - 10e-3) < 0.4e-3);  // the forged 0 mm never acted
}

TEST_CASE("replayed and unpaired frames at the node: refused, counted by reason, state untouched") {
  SecureBench b(helpers::default_config(), helpers::plant_config());
  for (int k = 0; k < 200; ++k) b.step(10e-3);
  const node::TxFrame old = b.last_sensor, old_auth = b.last_sensor_auth;
  for (int k = 0; k < 50; ++k) b.step(10e-3);
  const auto before = b.ctrl.stats();
  // A recorded genuine pair replayed: right MAC, used freshness.
  CHECK(b.ctrl.on_frame(old.id, old.data, old.dlc, b.now) == node::RxResult::AuthPending);
  CHECK(b.ctrl.on_frame(old_auth.id, old_auth.data, old_auth.dlc, b.now) == node::RxResult::Unauthenticated);
  CHECK(b.ctrl.stats().secoc_replayed == before.secoc_replayed + 1);
  // A data frame with no authentication frame, replaced by the next genuine one: unpaired.
  const node::TxFrame lone = sensor_frame(can::next_counter(b.sensor_counter), 0.0, 1.2e5);
  b.ctrl.on_frame(lone.id, lone.data, lone.dlc, b.now);
  b.step(10e-3);
  CHECK(b.ctrl.stats().secoc_unpaired == before.secoc_unpaired + 1);
  // A truncated authentication frame.
  b.ctrl.on_frame(old.id, old.data, old.dlc, b.now);
  CHECK(b.ctrl.on_frame(old_auth.id, old_auth.data, 4, b.now) == node::RxResult::Unauthenticated);
  CHECK(b.ctrl.stats().secoc_bad_mac == before.secoc_bad_mac + 1);
  // The replayed and the truncated frame are two errors in the E2E window (docs/SAFETY.md), below
  // its trip count; the genuine stream goes on with no rejection of its own and no trip.
  const auto mid = b.ctrl.stats();
  for (int k = 0; k < 50; ++k) b.step(10e-3);
  CHECK(b.ctrl.stats().sensor_rejected == mid.sensor_rejected);
  CHECK(b.ctrl.stats().sensor_accepted == mid.sensor_accepted + 50);
  CHECK(b.ctrl.stats().trips == 0);
}

TEST_CASE("the plant twin takes only authenticated valve commands") {
  SecureBench b(helpers::default_config(), helpers::plant_config());
  for (int k = 0; k < 20; ++k) b.step(10e-3);
  node::TxFrame f;
  f.id = can::kValveCmdId;
  can::encode(can::ValveCmdFrame{true, false, 0}, f.data);
  CHECK(b.plant.on_frame(f.id, f.data, f.dlc, b.now) == node::RxResult::AuthPending);
  CmacAes128 wrong(kOtherKey);
  node::TxFrame a;
  a.id = kValveCmdAuthId;
  CHECK(sign(wrong, can::kValveCmdDataId, f.data, f.dlc, 1ull << 40, a.data));
  CHECK(b.plant.on_frame(a.id, a.data, a.dlc, b.now) == node::RxResult::Unauthenticated);
  CHECK(b.plant.stats().secoc_refused == 1);
  // A command without its authentication frame is not in force either.
  node::PlantNode p(helpers::plant_config(), b.mac, 1, 0);
  CHECK(p.on_frame(f.id, f.data, f.dlc, 0) == node::RxResult::AuthPending);
  CHECK(!p.command().supply);
}

TEST_CASE("the controller node's tick with SecOC allocates nothing") {
  SecureBench b(helpers::default_config(), helpers::plant_config());
  for (int k = 0; k < 100; ++k) b.step(10e-3);
  const long ssl0 = g_ssl_allocs.load(), new0 = alloc_counter::count();
  for (int k = 0; k < 2000; ++k) b.step(k < 1000 ? 12e-3 : 3e-3);
  CHECK(g_ssl_allocs.load() == ssl0);
  CHECK(alloc_counter::count() == new0);
}

// The loop's warm-up (runtime/loop.hpp, WarmUp) mirrors the live node into a copy made once and
// rehearses the coming tick on the copy. The copy holds its own SecOC receivers and sender (fixed-size members) and
// the same keyed CMAC context: the rehearsal signs a valve command on the copy, which advances
// only the copy's freshness, and every MAC re-initialises the shared context from its key, so
// nothing of the rehearsal reaches the live node's frames. Bit-identical with and without it.
TEST_CASE("the warm-up's rehearsal on a copy: the live SecOC frames are bit-identical, nothing allocated") {
  const auto cc = helpers::default_config();
  SecureBench plain(cc, helpers::plant_config()), warmed(cc, helpers::plant_config());
  node::ControllerNode shadow = warmed.ctrl;
  bool same = true;
  long ssl0 = 0, new0 = 0;
  for (int k = 0; k < 1500; ++k) {
    if (k == 100) ssl0 = g_ssl_allocs.load(), new0 = alloc_counter::count();
    const double ref = k < 700 ? 10e-3 : 4e-3;
    shadow.mirror(warmed.ctrl);           // WarmUp::before: the mirror, then the rehearsal
    const std::uint64_t fresh = warmed.ctrl.stats().secoc_authenticated;
    (void)shadow.rehearse(warmed.now);
    same = same && warmed.ctrl.stats().secoc_authenticated == fresh;
    const auto a = plain.step(ref), b = warmed.step(ref);
    same = same && std::memcmp(a.valve.data, b.valve.data, 8) == 0 &&
           std::memcmp(a.valve_auth.data, b.valve_auth.data, 8) == 0;
  }
  CHECK(same);
  CHECK(g_ssl_allocs.load() == ssl0);
  CHECK(alloc_counter::count() == new0);
  CHECK(warmed.plant.stats().secoc_authenticated == 1500 && warmed.plant.stats().secoc_refused == 0);
  CHECK(warmed.ctrl.stats().secoc_bad_mac + warmed.ctrl.stats().secoc_replayed + warmed.ctrl.stats().secoc_unpaired == 0);
}

int main() {
  // Before OpenSSL allocates anything, so that every one of its allocations is counted.
  if (CRYPTO_set_mem_functions(ssl_malloc, ssl_realloc, ssl_free) != 1) {
    std::puts("CRYPTO_set_mem_functions failed");
    return 1;
  }
  return check::run_all();
}
