#include "can/secoc.hpp"

#include <cstring>

namespace clutchctl::can::secoc {

namespace {
void put_be64(std::uint64_t v, std::uint8_t* p) noexcept {
  for (int i = 7; i >= 0; --i, v >>= 8) p[i] = static_cast<std::uint8_t>(v);
}
std::uint32_t get_le32(const std::uint8_t* p) noexcept {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}
void put_le32(std::uint32_t v, std::uint8_t* p) noexcept {
  for (int i = 0; i < 4; ++i, v >>= 8) p[i] = static_cast<std::uint8_t>(v);
}
// The truncated MAC of `data` at `freshness` into out[0..kMacBytes).
bool truncated_mac(Mac& mac, std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc,
                   std::uint64_t freshness, std::uint8_t out[kMacBytes]) noexcept {
  std::uint8_t msg[kMessageBytes];
  std::uint8_t tag[kTagBytes];
  const std::size_t n = message(data_id, data, dlc, freshness, msg);
  if (!mac.tag(msg, n, tag)) return false;
  std::memcpy(out, tag, kMacBytes);
  return true;
}
// Equal without an early exit: the time taken says nothing about how many bytes matched.
bool same_mac(const std::uint8_t* a, const std::uint8_t* b) noexcept {
  unsigned diff = 0;
  for (std::size_t i = 0; i < kMacBytes; ++i) diff |= unsigned(a[i] ^ b[i]);
  return diff == 0;
}
bool mac_matches(Mac& mac, std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc,
                 std::uint64_t freshness, const std::uint8_t* sent) noexcept {
  std::uint8_t m[kMacBytes];
  return truncated_mac(mac, data_id, data, dlc, freshness, m) && same_mac(m, sent);
}
}  // namespace

std::size_t message(std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc, std::uint64_t freshness,
                    std::uint8_t out[kMessageBytes]) noexcept {
  const std::size_t n = dlc > 8 ? 8 : dlc;
  out[0] = static_cast<std::uint8_t>(data_id >> 8);
  out[1] = static_cast<std::uint8_t>(data_id);
  std::memcpy(out + 2, data, n);
  put_be64(freshness, out + 2 + n);
  return 2 + n + 8;
}

bool sign(Mac& mac, std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc, std::uint64_t freshness,
          std::uint8_t auth[8]) noexcept {
  put_le32(static_cast<std::uint32_t>(freshness), auth);
  if (truncated_mac(mac, data_id, data, dlc, freshness, auth + kFreshnessBytes)) return true;
  std::memset(auth, 0, 8);
  return false;
}

bool Sender::sign(Mac& mac, std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc,
                  std::uint8_t auth[8]) noexcept {
  return secoc::sign(mac, data_id, data, dlc, next_++, auth);
}

const char* to_string(Verdict v) noexcept {
  switch (v) {
    case Verdict::Ok: return "ok";
    case Verdict::Unpaired: return "unpaired";
    case Verdict::BadDlc: return "bad_dlc";
    case Verdict::Replayed: return "replayed";
    case Verdict::BadMac: return "bad_mac";
  }
  return "?";
}

bool Receiver::hold(const std::uint8_t data[8], std::uint8_t dlc) noexcept {
  const bool dropped = have_held_;
  std::memcpy(held_, data, 8);
  held_dlc_ = dlc;
  have_held_ = true;
  return dropped;
}

Verdict Receiver::verify(Mac& mac, const std::uint8_t auth[8], std::uint8_t auth_dlc, std::uint8_t out[8],
                         std::uint8_t& out_dlc) noexcept {
  if (!have_held_) return Verdict::Unpaired;
  have_held_ = false;
  if (auth_dlc != kAuthDlc) return Verdict::BadDlc;
  const std::uint32_t truncated = get_le32(auth);
  const std::uint64_t fv = reconstruct(last_, truncated);
  const std::uint8_t* sent = auth + kFreshnessBytes;
  if (!mac_matches(mac, data_id_, held_, held_dlc_, fv, sent)) {
    // The same low bits one wrap lower are a value at or below the reference: if the MAC holds
    // there, the frame is genuine but old (one extra MAC, on failures only).
    const std::uint64_t old = fv - (std::uint64_t{1} << 32);
    if (fv > (std::uint64_t{1} << 32) && mac_matches(mac, data_id_, held_, held_dlc_, old, sent))
      return Verdict::Replayed;
    return Verdict::BadMac;
  }
  last_ = fv;
  std::memcpy(out, held_, 8);
  out_dlc = held_dlc_;
  return Verdict::Ok;
}

}  // namespace clutchctl::can::secoc
