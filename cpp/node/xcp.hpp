// An XCP slave on CAN (ASAM MCD-1 XCP 1.x, CAN transport) for the controller node: the pure
// protocol logic, no OS and no clock, so clutchd, the Python bridge and the tests run the same
// object (docs/XCP.md). It measures the node's signals and calibrates the controller
// parameters of the registry (for_each_field).
//
// Per 1 ms period the runner calls, besides the node's own calls (controller_node.hpp):
//   on_frame(...)           for every frame read this period (true: it was the XCP CRO)
//   service(out)            BETWEEN ticks: the queued commands answered; an accepted
//                           calibration write is applied to the node here, never inside a tick
//   node.tick(now) -> t
//   sample(t, out)          after the tick: the signal block updated, the running DAQ lists'
//                           ODTs into DTO frames (the one event channel: the 1 ms tick)
// All three are real-time safe: fixed-size buffers, no allocation, no locks, no throw. The
// construction (the parameter table) and the A2L text (node/a2l.hpp) are configure time.
//
// Memory map (address extension 0, byte granularity, Intel byte order):
//   kSignalBase + offsetof(Signals, m)        the signals of the latest tick (read only)
//   kParamBase  + offset of the leaf field    the node's ControllerParams, leaf by leaf
// A write must stay inside one parameter; it takes effect once all the parameter's bytes are
// written (an 8-byte double takes two DOWNLOADs on CAN) and is then checked against the
// registry's limits and ControllerNodeConfig::validate(), and refused where a live change is not
// safe (type, period, the model, the valve timing, the cores that copy their parameters).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "model/fields.hpp"
#include "node/controller_node.hpp"
#include "node/node_common.hpp"

namespace clutchctl::node::xcp {

// Free identifiers at the bottom of the priority order (can/clutchctl.dbc documents them):
// measurement and calibration must never delay a control frame.
constexpr std::uint32_t kCroId = 0x7F0;  // master -> slave: commands (CRO)
constexpr std::uint32_t kDtoId = 0x7F1;  // slave -> master: responses, errors, DAQ (DTO)

constexpr std::uint32_t kSignalBase = 0x00010000;
constexpr std::uint32_t kParamBase = 0x00020000;

constexpr int kMaxCto = 8, kMaxDto = 8;  // classic CAN
constexpr int kMaxDaqLists = 4;          // dynamic DAQ: pools shared by the lists
constexpr int kMaxOdts = 8;              // total; also the most DTO frames one tick sends
constexpr int kMaxEntries = 48;          // total
constexpr int kMaxUpload = 252;          // UPLOAD in slave block mode: 36 frames of 7 bytes
constexpr int kQueue = 4;                // commands waiting for service()
constexpr int kWriteLog = 32;            // accepted writes not yet drained by the runner

// The signals of one tick, as DAQ and polling read them. SI units; float32 keeps a DAQ sample of
// x1, p and the valves in two CAN frames. Standard layout: the offsets are the addresses.
struct Signals {
  std::uint32_t tick = 0;          // node ticks since start
  float x1 = 0, p = 0, ref = 0;    // latest accepted sample [m], [Pa abs]; reference [m]
  float x2_hat = 0, x3 = 0, x3_err = 0, z1 = 0, z2 = 0, z3 = 0, V1 = 0, V2 = 0, s = 0;
  float Kl_hat = 0, Ml_hat = 0, Ll_hat = 0, Fc_hat = 0, p_eq_std = 0;  // controller IV
  std::uint16_t faults = 0;        // fault conditions present (can::fault bits)
  std::int8_t w = 0;               // the law's command before dead band and timing
  std::uint8_t supply = 0, exhaust = 0;  // what the valve command frame says
  std::uint8_t law = 0, reason = 0, iv_mode = 0, timing_limited = 0;
  std::uint8_t safe = 0, enabled = 0, type = 0;  // node state; active controller (TypeCode)
};

// What a memory cell holds (the A2L datatype).
enum class Type : std::uint8_t { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64 };
const char* a2l_type(Type t) noexcept;  // "UBYTE", ..., "FLOAT64_IEEE"
int type_size(Type t) noexcept;

struct SignalInfo {
  const char* name;
  const char* unit;
  Type type;
  std::uint32_t address;
  double lo, hi;  // physical range (the A2L limits)
  const char* doc;
};
// Every signal of Signals, in address order.
const std::vector<SignalInfo>& signals();

struct ParamInfo {
  std::string name;   // registry path: "gains.k", "timing.t_on_min_supply", ...
  FieldInfo field;    // unit, limits, doc of the registry
  Type type;
  std::uint32_t address;
  bool live;          // may be written while the node runs
};

// An accepted calibration write, for the runner to log.
struct CalWrite {
  std::uint64_t tick = 0;  // node ticks when it was applied (between tick-1 and tick)
  int param = -1;          // index into XcpSlave::params()
  double before = 0, after = 0;
};

// Frames to send, in order. Fixed capacity: the largest UPLOAD or the DAQ lists of one tick.
struct Out {
  std::array<TxFrame, 40> frame{};
  int n = 0;
  void clear() noexcept { n = 0; }
};

// The counters of a session, for tests and the daemon's summary.
struct XcpStats {
  std::uint64_t commands = 0, errors = 0, dropped_commands = 0;
  std::uint64_t writes_accepted = 0, writes_refused = 0, writes_unlogged = 0;
  std::uint64_t daq_frames = 0;
};

class XcpSlave {
 public:
  // The node is borrowed (it outlives the slave). Configure time: builds the parameter table.
  explicit XcpSlave(ControllerNode& node, std::uint32_t cro_id = kCroId, std::uint32_t dto_id = kDtoId);

  bool on_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc) noexcept;
  void service(Out& out) noexcept;
  void sample(const ControllerTick& t, Out& out) noexcept;

  // The oldest accepted write not yet drained (false: none).
  bool pop_write(CalWrite& w) noexcept;

  const std::vector<ParamInfo>& params() const noexcept { return params_; }
  const Signals& signals_now() const noexcept { return sig_; }
  const XcpStats& stats() const noexcept { return stats_; }
  bool connected() const noexcept { return connected_; }
  bool daq_running() const noexcept;
  std::uint32_t cro_id() const noexcept { return cro_; }
  std::uint32_t dto_id() const noexcept { return dto_; }
  // A buffer for the runner's calls (one per slave: no frame array on the loop's stack).
  Out& tx() noexcept { return tx_; }

 private:
  struct Entry { const std::uint8_t* src = nullptr; std::uint8_t size = 0; };
  struct Odt { std::uint8_t first_entry = 0, entries = 0; };
  struct DaqList {
    std::uint8_t first_odt = 0, odts = 0;
    std::uint8_t mode = 0, prescaler = 1, countdown = 0;
    bool selected = false, running = false;
  };
  enum class Alloc : std::uint8_t { Free, Daq, Odt, Entry };

  void command(const std::uint8_t* c, int len, Out& out) noexcept;
  void ok(Out& out, const std::uint8_t* data = nullptr, int n = 0) noexcept;
  void error(Out& out, std::uint8_t code) noexcept;
  const std::uint8_t* readable(std::uint32_t addr, int n) const noexcept;
  void upload(std::uint32_t addr, int n, Out& out) noexcept;
  void download(const std::uint8_t* data, int n, Out& out) noexcept;
  std::uint8_t commit(int param) noexcept;  // 0 or an XCP error code
  int param_at(std::uint32_t addr, int n) const noexcept;
  void free_daq() noexcept;
  void stop_all() noexcept;

  ControllerNode& node_;
  std::uint32_t cro_, dto_;
  std::vector<ParamInfo> params_;  // configure time; read only on the 1 ms path
  ControllerParams cal_;           // what the node runs (uploads read it)
  ControllerParams staged_;        // bytes of a write not yet complete
  int staged_param_ = -1;
  std::uint64_t staged_mask_ = 0;  // bytes of staged_param_ written so far
  Signals sig_{};

  bool connected_ = false;
  std::uint32_t mta_ = 0;
  std::array<std::array<std::uint8_t, 8>, kQueue> queue_{};
  std::array<std::uint8_t, kQueue> queue_len_{};
  int q_head_ = 0, q_count_ = 0;

  Alloc alloc_ = Alloc::Free;
  std::array<DaqList, kMaxDaqLists> daq_{};
  std::array<Odt, kMaxOdts> odt_{};
  std::array<Entry, kMaxEntries> entry_{};
  int n_daq_ = 0, n_odt_ = 0, n_entry_ = 0;
  int ptr_daq_ = -1, ptr_entry_ = 0, ptr_end_ = 0;  // SET_DAQ_PTR / WRITE_DAQ

  std::array<CalWrite, kWriteLog> log_{};
  int log_head_ = 0, log_count_ = 0;
  XcpStats stats_;
  Out tx_;
};

}  // namespace clutchctl::node::xcp
