// SecOC-style authentication of the loop frames (docs/SAFETY.md, "SecOC"): a truncated MAC and
// a truncated freshness value in a companion authentication frame sent right after each
// secured data frame (sensor, valve command, reference). This part is pure (no OpenSSL, no
// OS): the MAC primitive comes in through the Mac interface, so the node library, the wheel's
// extension and the fuzzers build without libcrypto; can/secoc_openssl.hpp has the
// CMAC-AES-128 implementation that clutchd and clutch-plant use. Allocation-free, noexcept.
#pragma once

#include <cstddef>
#include <cstdint>

#include "can/frames.hpp"

namespace clutchctl::can::secoc {

constexpr std::size_t kKeyBytes = 16;        // AES-128
constexpr std::size_t kTagBytes = 16;        // a full CMAC tag
constexpr std::size_t kMacBytes = 4;         // sent: the tag's first 32 bits (SecOC truncation)
constexpr std::size_t kFreshnessBytes = 4;   // sent: the freshness value's low 32 bits
constexpr std::uint8_t kAuthDlc = 8;         // authentication frame: freshness 0..3, MAC 4..7
// Authenticated message: Data ID (big endian) || the data frame's dlc bytes || the full 64-bit
// freshness value (big endian), the AUTOSAR order DataId | AuthenticPdu | FreshnessValue. The
// PDU goes in at its own length, so the MAC covers the DLC: a shortened copy of a frame (the
// same bytes, fewer of them) has a message of another length and fails the MAC.
constexpr std::size_t kMessageBytes = 2 + 8 + 8;  // the longest (dlc 8)

// Authentication frame IDs (can/clutchctl.dbc): each just below its data frame in priority, so
// that on the bus it follows the data frame it authenticates.
constexpr std::uint32_t kSensorAuthId = 0x102;
constexpr std::uint32_t kValveCmdAuthId = 0x103;
constexpr std::uint32_t kReferenceAuthId = 0x111;

// The authentication frames' layout (compared against the DBC by the tests, like kSignals).
// No E2E of their own (Data ID 0): the MAC covers them, and a corrupted one fails it.
namespace sig {
inline constexpr SignalLayout kSnsAuthFreshness{kSensorAuthId, "SNA_Freshness", 0, 32, false, 1, 0, 0, 0xFFFFFFFFu, -1, "", 1};
inline constexpr SignalLayout kSnsAuthMac{kSensorAuthId, "SNA_Mac", 32, 32, false, 1, 0, 0, 0xFFFFFFFFu, -1, "", 1};
inline constexpr SignalLayout kVlvAuthFreshness{kValveCmdAuthId, "VLA_Freshness", 0, 32, false, 1, 0, 0, 0xFFFFFFFFu, -1, "", 1};
inline constexpr SignalLayout kVlvAuthMac{kValveCmdAuthId, "VLA_Mac", 32, 32, false, 1, 0, 0, 0xFFFFFFFFu, -1, "", 1};
inline constexpr SignalLayout kRefAuthFreshness{kReferenceAuthId, "REA_Freshness", 0, 32, false, 1, 0, 0, 0xFFFFFFFFu, -1, "", 1};
inline constexpr SignalLayout kRefAuthMac{kReferenceAuthId, "REA_Mac", 32, 32, false, 1, 0, 0, 0xFFFFFFFFu, -1, "", 1};
}  // namespace sig
inline constexpr SignalLayout kAuthSignals[] = {sig::kSnsAuthFreshness, sig::kSnsAuthMac, sig::kVlvAuthFreshness,
                                                sig::kVlvAuthMac,       sig::kRefAuthFreshness, sig::kRefAuthMac};
inline constexpr FrameLayout kAuthFrames[] = {
    {kSensorAuthId, "ClutchSensorAuth", 0, kAuthDlc, 1e-3, "CLUTCH_SENSOR"},
    {kValveCmdAuthId, "ClutchValveCmdAuth", 0, kAuthDlc, 1e-3, "CLUTCH_CTRL"},
    {kReferenceAuthId, "ClutchReferenceAuth", 0, kAuthDlc, 10e-3, "TCU"}};

// The MAC primitive: the full tag of msg[0..n). False if the library failed (then nothing is
// sent, and a frame to verify counts as forged). Stateful (a pre-keyed context), so not const.
class Mac {
 public:
  virtual bool tag(const std::uint8_t* msg, std::size_t n, std::uint8_t out[kTagBytes]) noexcept = 0;

 protected:
  ~Mac() = default;
};

// Writes the message into out and returns its length, 10 + dlc (a dlc above 8 counts as 8, as
// SocketCAN's classic frames carry at most 8 bytes).
std::size_t message(std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc, std::uint64_t freshness,
                    std::uint8_t out[kMessageBytes]) noexcept;

// The smallest freshness value above `last` whose low 32 bits are `truncated`: the receiver's
// reconstruction (any run of up to 2^32 - 1 lost frames is bridged).
constexpr std::uint64_t reconstruct(std::uint64_t last, std::uint32_t truncated) noexcept {
  const std::uint64_t c = (last & ~std::uint64_t{0xFFFFFFFFu}) | truncated;
  return c > last ? c : c + (std::uint64_t{1} << 32);
}

// Writes the authentication frame (8 bytes) of the data frame data[0..dlc). False if the MAC
// failed.
bool sign(Mac& mac, std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc, std::uint64_t freshness,
          std::uint8_t auth[8]) noexcept;

// The sending side of one stream: freshness start, +1 per frame. The start must exceed every
// value an earlier run of this sender used (clutchd and clutch-plant take the wall clock in ms:
// at most one frame per ms keeps a run below the next run's start).
class Sender {
 public:
  explicit Sender(std::uint64_t start = 1) noexcept : next_(start) {}
  bool sign(Mac& mac, std::uint16_t data_id, const std::uint8_t data[8], std::uint8_t dlc,
            std::uint8_t auth[8]) noexcept;
  std::uint64_t next() const noexcept { return next_; }

 private:
  std::uint64_t next_;
};

enum class Verdict : std::uint8_t {
  Ok = 0,
  Unpaired = 1,  // an authentication frame with no data frame waiting (or a data frame dropped
                 // unauthenticated because another one came first)
  BadDlc = 2,    // an authentication frame of the wrong length
  Replayed = 3,  // the MAC is right for a freshness value already used: a recorded frame
  BadMac = 4,    // the MAC does not match (a forger without the key, or corruption)
};
const char* to_string(Verdict v) noexcept;

// The receiving side of one stream: the latest data frame waits for its authentication frame;
// a frame is released only with a MAC over it and a freshness value above every one accepted
// before, which then becomes the reference (strictly increasing: a replay never passes).
// `reference` is where reconstruction starts before the first frame: the runtime gives its own
// wall clock in ms minus 2^31, so that a sender whose clock is within about 24 days of ours
// is found at once (the tests start at 0 with small values).
class Receiver {
 public:
  explicit Receiver(std::uint16_t data_id = 0, std::uint64_t reference = 0) noexcept
      : data_id_(data_id), last_(reference) {}
  // Holds a data frame; true if it replaced one that was never authenticated.
  bool hold(const std::uint8_t data[8], std::uint8_t dlc) noexcept;
  // Checks an authentication frame against the held data frame; on Ok, out/out_dlc are that
  // frame. The held frame is used up either way (one authentication frame per data frame).
  Verdict verify(Mac& mac, const std::uint8_t auth[8], std::uint8_t auth_dlc, std::uint8_t out[8],
                 std::uint8_t& out_dlc) noexcept;
  std::uint64_t freshness() const noexcept { return last_; }  // latest accepted (or the start reference)

 private:
  std::uint16_t data_id_;
  std::uint8_t held_[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::uint8_t held_dlc_ = 0;
  bool have_held_ = false;
  std::uint64_t last_;
};

}  // namespace clutchctl::can::secoc
