// What the nodes and the OS layer exchange: raw frames, the CAN identifiers of a deployment and
// the bus error kinds the port reports. No OS dependency.
#pragma once

#include <cstdint>
#include <cstring>

#include "can/frames.hpp"
#include "can/secoc.hpp"

namespace clutchctl::node {

// A classic CAN data frame as the node produces it; the port sends `data[0..dlc)` under `id`.
struct TxFrame {
  std::uint32_t id = 0;
  std::uint8_t dlc = can::kDlc;
  std::uint8_t data[8] = {0, 0, 0, 0, 0, 0, 0, 0};
};

// The identifiers a deployment uses (defaults: the DBC). Standard 11-bit IDs only.
struct CanIds {
  std::uint32_t sensor = can::kSensorId;
  std::uint32_t valve_cmd = can::kValveCmdId;
  std::uint32_t reference = can::kReferenceId;
  std::uint32_t status = can::kStatusId;
  std::uint32_t load_estimate = can::kLoadEstimateId;  // sent while controller IV is active
  std::uint32_t supervisor = can::kSupervisorId;       // the supervisor's state, with the status
  // SecOC authentication frames (used only with a key, docs/SAFETY.md "SecOC").
  std::uint32_t sensor_auth = can::secoc::kSensorAuthId;
  std::uint32_t valve_cmd_auth = can::secoc::kValveCmdAuthId;
  std::uint32_t reference_auth = can::secoc::kReferenceAuthId;
};

// Bus problems the port reports (from SocketCAN error frames or a failed write).
enum class BusEvent : std::uint8_t {
  ErrorPassive = 1,  // a controller error counter passed 127 (warning: the bus is degrading)
  BusOff = 2,        // the CAN controller went bus-off: nothing we send reaches the bus
  Restarted = 3,     // the controller restarted after bus-off
  TxFailed = 4,      // a frame could not be queued (ENOBUFS: TX queue full, or another error)
  TxOk = 5,          // a frame was queued
};

// Why on_frame did not take a frame: for tests, statistics and replay.
enum class RxResult : std::uint8_t {
  Accepted = 0,
  Ignored = 1,       // not a frame this node consumes
  BadDlc = 2,
  BadCrc = 3,
  BadCounter = 4,    // counter 15, repeated, or out of sequence
  OutOfRange = 5,    // CRC fine but an undefined code
  // SecOC only: a data frame held until its authentication frame arrives (not yet judged)
  AuthPending = 6,
  // SecOC only: not authenticated (MAC wrong, freshness replayed, no or a second data frame)
  Unauthenticated = 7,
};
const char* to_string(RxResult r) noexcept;

inline RxResult rx_result(can::DecodeStatus s) noexcept {
  switch (s) {
    case can::DecodeStatus::Ok: return RxResult::Accepted;
    case can::DecodeStatus::BadDlc: return RxResult::BadDlc;
    case can::DecodeStatus::BadCrc: return RxResult::BadCrc;
    case can::DecodeStatus::BadCounter: return RxResult::BadCounter;
    case can::DecodeStatus::OutOfRange: return RxResult::OutOfRange;
  }
  return RxResult::BadCrc;
}

// Copies up to 8 received bytes into a zero-padded buffer: decode always reads 8 bytes, and a
// short frame must not expose stale bytes (decode rejects it on its DLC anyway).
inline void copy_payload(const std::uint8_t* data, std::uint8_t dlc, std::uint8_t out[8]) noexcept {
  std::memset(out, 0, 8);
  if (data != nullptr) std::memcpy(out, data, dlc < 8 ? dlc : 8);
}

// Counters that run as long as the node does stop at kRunMax instead of overflowing.
constexpr int kRunMax = 1 << 30;
inline void saturating_inc(int& n) noexcept {
  if (n < kRunMax) ++n;
}

// now - then [ns] for node times, modulo 2^64: a clock that wraps (or a huge timestamp from a
// log) gives the short elapsed time across the wrap instead of signed overflow (undefined
// behaviour). The unsigned difference read back as signed (two's complement, as every target
// compiler defines it): a time that went backwards stays negative.
constexpr std::int64_t elapsed_ns(std::int64_t now, std::int64_t then) noexcept {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(now) - static_cast<std::uint64_t>(then));
}

constexpr std::int64_t seconds_to_ns(double s) noexcept {
  return static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}

}  // namespace clutchctl::node
