#include "node/xcp.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

namespace clutchctl::node::xcp {

namespace {

// Command codes and error codes of ASAM MCD-1 XCP 1.x that this slave knows.
namespace cmd {
constexpr std::uint8_t kConnect = 0xFF, kDisconnect = 0xFE, kGetStatus = 0xFD, kSynch = 0xFC,
                       kGetCommModeInfo = 0xFB, kSetMta = 0xF6, kUpload = 0xF5, kShortUpload = 0xF4,
                       kDownload = 0xF0, kSetDaqPtr = 0xE2, kWriteDaq = 0xE1, kSetDaqListMode = 0xE0,
                       kStartStopDaqList = 0xDE, kStartStopSynch = 0xDD, kGetDaqProcessorInfo = 0xDA,
                       kGetDaqResolutionInfo = 0xD9, kGetDaqEventInfo = 0xD7, kFreeDaq = 0xD6,
                       kAllocDaq = 0xD5, kAllocOdt = 0xD4, kAllocOdtEntry = 0xD3;
}
namespace err {
constexpr std::uint8_t kCmdSynch = 0x00, kDaqActive = 0x11, kCmdUnknown = 0x20, kCmdSyntax = 0x21,
                       kOutOfRange = 0x22, kWriteProtected = 0x23, kAccessDenied = 0x24,
                       kModeNotValid = 0x27, kSequence = 0x29, kDaqConfig = 0x2A, kMemoryOverflow = 0x30;
}
constexpr std::uint8_t kRes = 0xFF, kErr = 0xFE;

std::uint16_t u16(const std::uint8_t* b) noexcept { return std::uint16_t(b[0] | (b[1] << 8)); }
std::uint32_t u32(const std::uint8_t* b) noexcept {
  return std::uint32_t(b[0]) | (std::uint32_t(b[1]) << 8) | (std::uint32_t(b[2]) << 16) | (std::uint32_t(b[3]) << 24);
}

template <class V> constexpr Type type_of() {
  if constexpr (std::is_enum_v<V>) return type_of<std::underlying_type_t<V>>();
  else if constexpr (std::is_floating_point_v<V>) return sizeof(V) == 4 ? Type::F32 : Type::F64;
  else if constexpr (std::is_signed_v<V>)
    return sizeof(V) == 1 ? Type::I8 : sizeof(V) == 2 ? Type::I16 : sizeof(V) == 4 ? Type::I32 : Type::I64;
  else return sizeof(V) == 1 ? Type::U8 : sizeof(V) == 2 ? Type::U16 : sizeof(V) == 4 ? Type::U32 : Type::U64;
}

double value_of(Type t, const std::uint8_t* b) noexcept {
  switch (t) {
#define CASE(T, C) \
  case Type::T: { C v; std::memcpy(&v, b, sizeof v); return double(v); }
    CASE(U8, std::uint8_t) CASE(I8, std::int8_t) CASE(U16, std::uint16_t) CASE(I16, std::int16_t)
    CASE(U32, std::uint32_t) CASE(I32, std::int32_t) CASE(U64, std::uint64_t) CASE(I64, std::int64_t)
    CASE(F32, float) CASE(F64, double)
#undef CASE
  }
  return 0.0;
}

template <class T, class = void> struct has_fields : std::false_type {};
template <class T>
struct has_fields<T, std::void_t<decltype(T::for_each_field(std::declval<void (*)(const FieldInfo&, int T::*)>()))>>
    : std::true_type {};

// The fields Controller::step reads from its parameters on every tick (controller.cpp) and that
// no core copies at construction: only these may change while the node runs. The model, the
// filter pole, the valve timing and IV's, PID's and SMC's parameters are copied into their cores
// (and the guard) at configure time; period and type are the schedule and the law itself.
bool live_field(const std::string& name) {
  static const char* const kLive[] = {"eps", "dead_band", "x1_meas_min", "x1_meas_max",
                                      "p_meas_min", "p_meas_max", "x2_meas_max"};
  if (name.rfind("gains.", 0) == 0) return true;
  for (const char* n : kLive)
    if (name == n) return true;
  return false;
}

template <class S>
void collect(S& obj, const std::uint8_t* base, const std::string& prefix, std::vector<ParamInfo>& out) {
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    V& v = obj.*mp;
    const std::string name = prefix + f.name;
    if constexpr (std::is_class_v<V>) {
      if constexpr (has_fields<V>::value) collect(v, base, name + ".", out);
    } else {
      const auto off = reinterpret_cast<const std::uint8_t*>(&v) - base;
      out.push_back(ParamInfo{name, f, type_of<V>(), kParamBase + std::uint32_t(off), live_field(name)});
    }
  });
}

}  // namespace

const char* a2l_type(Type t) noexcept {
  switch (t) {
    case Type::U8: return "UBYTE";
    case Type::I8: return "SBYTE";
    case Type::U16: return "UWORD";
    case Type::I16: return "SWORD";
    case Type::U32: return "ULONG";
    case Type::I32: return "SLONG";
    case Type::U64: return "A_UINT64";
    case Type::I64: return "A_INT64";
    case Type::F32: return "FLOAT32_IEEE";
    case Type::F64: return "FLOAT64_IEEE";
  }
  return "UBYTE";
}

int type_size(Type t) noexcept {
  switch (t) {
    case Type::U8: case Type::I8: return 1;
    case Type::U16: case Type::I16: return 2;
    case Type::U32: case Type::I32: case Type::F32: return 4;
    case Type::U64: case Type::I64: case Type::F64: return 8;
  }
  return 1;
}

const std::vector<SignalInfo>& signals() {
  constexpr double kF = 3.4e38;
#define SIG(m, unit, type, lo, hi, doc) \
  SignalInfo{#m, unit, Type::type, kSignalBase + std::uint32_t(offsetof(Signals, m)), lo, hi, doc}
  static const std::vector<SignalInfo> s = {
      SIG(tick, "", U32, 0, 4294967295.0, "node ticks since start (1 ms each)"),
      SIG(x1, "m", F32, -2e-3, 30.767e-3, "position, the latest accepted sensor sample"),
      SIG(p, "Pa", F32, 0, 2.09715e6, "absolute chamber pressure, the latest accepted sensor sample"),
      SIG(ref, "m", F32, -2e-3, 30.767e-3, "position reference, the latest accepted reference frame"),
      SIG(x2_hat, "m/s", F32, -kF, kF, "velocity estimate the law used"),
      SIG(x3, "J", F32, -kF, kF, "x3 = p V(x1)"),
      SIG(x3_err, "J", F32, -kF, kF, "x3 - x3*"),
      SIG(z1, "m", F32, -kF, kF, "backstepping z1"),
      SIG(z2, "m/s", F32, -kF, kF, "backstepping z2"),
      SIG(z3, "", F32, -kF, kF, "backstepping z3"),
      SIG(V1, "", F32, -kF, kF, "Lyapunov function of law I, eq (4)"),
      SIG(V2, "", F32, -kF, kF, "Lyapunov function of law II, eq (14)"),
      SIG(s, "", F32, -kF, kF, "switching function of law II"),
      SIG(Kl_hat, "N", F32, -kF, kF, "controller IV: load estimate Kl (NaN for the others)"),
      SIG(Ml_hat, "N/m", F32, -kF, kF, "controller IV: load estimate Ml"),
      SIG(Ll_hat, "1/m", F32, -kF, kF, "controller IV: load estimate Ll"),
      SIG(Fc_hat, "N", F32, -kF, kF, "controller IV: Coulomb friction estimate"),
      SIG(p_eq_std, "Pa", F32, -kF, kF, "controller IV: std of the equilibrium pressure estimate"),
      SIG(faults, "", U16, 0, 65535, "fault conditions present (STS_FaultCode bits)"),
      SIG(w, "", I8, -1, 1, "the law's command before dead band and timing (+1 supply, -1 exhaust)"),
      SIG(supply, "", U8, 0, 1, "supply valve commanded open"),
      SIG(exhaust, "", U8, 0, 1, "exhaust valve commanded open"),
      SIG(law, "", U8, 0, 2, "active law: 0 off, 1 local, 2 global"),
      SIG(reason, "", U8, 0, 8, "why the valves are off (OffReason)"),
      SIG(iv_mode, "", U8, 0, 4, "controller IV's mode (RobustMode)"),
      SIG(timing_limited, "", U8, 0, 1, "the valve timing limits changed the command"),
      SIG(safe, "", U8, 0, 1, "the node is in its safe state"),
      SIG(enabled, "", U8, 0, 1, "a valid reference with enable = 1 is in force"),
      SIG(type, "", U8, 0, 6, "active controller: 1 I .. 4 IV, 5 PID, 6 SMC"),
  };
#undef SIG
  return s;
}

XcpSlave::XcpSlave(ControllerNode& node, std::uint32_t cro_id, std::uint32_t dto_id)
    : node_(node), cro_(cro_id), dto_(dto_id), cal_(node.config().controller), staged_(cal_) {
  collect(cal_, reinterpret_cast<const std::uint8_t*>(&cal_), "", params_);
}

bool XcpSlave::on_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc) noexcept {
  if (can_id != cro_) return false;
  if (dlc == 0 || data == nullptr) return true;
  if (q_count_ == kQueue) {
    ++stats_.dropped_commands;
    return true;
  }
  const int i = (q_head_ + q_count_) % kQueue;
  queue_len_[i] = dlc < 8 ? dlc : 8;
  std::memset(queue_[i].data(), 0, 8);
  std::memcpy(queue_[i].data(), data, queue_len_[i]);
  ++q_count_;
  return true;
}

void XcpSlave::service(Out& out) noexcept {
  while (q_count_ > 0) {
    const int i = q_head_;
    q_head_ = (q_head_ + 1) % kQueue;
    --q_count_;
    command(queue_[i].data(), queue_len_[i], out);
  }
}

void XcpSlave::ok(Out& out, const std::uint8_t* data, int n) noexcept {
  if (out.n >= int(out.frame.size())) return;
  TxFrame& f = out.frame[std::size_t(out.n++)];
  f.id = dto_;
  f.data[0] = kRes;
  if (n > 7) n = 7;
  if (n > 0) std::memcpy(f.data + 1, data, std::size_t(n));
  f.dlc = std::uint8_t(1 + n);
}

void XcpSlave::error(Out& out, std::uint8_t code) noexcept {
  ++stats_.errors;
  if (out.n >= int(out.frame.size())) return;
  TxFrame& f = out.frame[std::size_t(out.n++)];
  f.id = dto_;
  f.data[0] = kErr;
  f.data[1] = code;
  f.dlc = 2;
}

bool XcpSlave::daq_running() const noexcept {
  for (int i = 0; i < n_daq_; ++i)
    if (daq_[std::size_t(i)].running) return true;
  return false;
}

const std::uint8_t* XcpSlave::readable(std::uint32_t addr, int n) const noexcept {
  const auto in = [&](std::uint32_t base, std::size_t size) {
    return addr >= base && std::uint64_t(addr) + std::uint64_t(n) <= std::uint64_t(base) + size;
  };
  if (in(kSignalBase, sizeof(Signals))) return reinterpret_cast<const std::uint8_t*>(&sig_) + (addr - kSignalBase);
  if (in(kParamBase, sizeof(ControllerParams)))
    return reinterpret_cast<const std::uint8_t*>(&cal_) + (addr - kParamBase);
  return nullptr;
}

void XcpSlave::upload(std::uint32_t addr, int n, Out& out) noexcept {
  const std::uint8_t* src = readable(addr, n);
  if (src == nullptr) return error(out, err::kAccessDenied);
  // Slave block mode: 7 bytes per response frame, each with the RES code.
  for (int done = 0; done < n; done += 7) ok(out, src + done, n - done < 7 ? n - done : 7);
  mta_ = addr + std::uint32_t(n);
}

int XcpSlave::param_at(std::uint32_t addr, int n) const noexcept {
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const ParamInfo& p = params_[i];
    if (addr >= p.address && addr + std::uint32_t(n) <= p.address + std::uint32_t(type_size(p.type)))
      return int(i);
  }
  return -1;
}

void XcpSlave::download(const std::uint8_t* data, int n, Out& out) noexcept {
  const int pi = param_at(mta_, n);
  if (pi < 0) {
    ++stats_.writes_refused;
    return error(out, readable(mta_, n) ? err::kWriteProtected : err::kAccessDenied);
  }
  const ParamInfo& p = params_[std::size_t(pi)];
  if (!p.live) {
    ++stats_.writes_refused;
    return error(out, err::kWriteProtected);
  }
  if (pi != staged_param_) {  // a new parameter: a partial write of another one is dropped
    staged_ = cal_;
    staged_param_ = pi;
    staged_mask_ = 0;
  }
  const std::uint32_t off = mta_ - kParamBase, rel = mta_ - p.address;
  std::memcpy(reinterpret_cast<std::uint8_t*>(&staged_) + off, data, std::size_t(n));
  for (int i = 0; i < n; ++i) staged_mask_ |= std::uint64_t(1) << (rel + std::uint32_t(i));
  mta_ += std::uint32_t(n);
  const std::uint64_t all = (std::uint64_t(1) << type_size(p.type)) - 1;
  if (staged_mask_ != all) return ok(out);  // more bytes of this parameter to come
  const std::uint8_t e = commit(pi);
  staged_param_ = -1;
  if (e != 0) {
    ++stats_.writes_refused;
    return error(out, e);
  }
  ok(out);
}

std::uint8_t XcpSlave::commit(int pi) noexcept {
  const ParamInfo& p = params_[std::size_t(pi)];
  const std::uint32_t off = p.address - kParamBase;
  const auto* now = reinterpret_cast<const std::uint8_t*>(&cal_) + off;
  const auto* next = reinterpret_cast<const std::uint8_t*>(&staged_) + off;
  const double before = value_of(p.type, now), after = value_of(p.type, next);
  if (!within(p.field, after)) return err::kOutOfRange;
  // The rules between fields (x1_meas_min below x1_meas_max, every controller type's own
  // checks, the coded ranges of the frames): the node's configuration with the new value.
  ControllerNodeConfig cfg = node_.config();
  cfg.controller = cal_;
  std::memcpy(reinterpret_cast<std::uint8_t*>(&cfg.controller) + off, next, std::size_t(type_size(p.type)));
  if (!cfg.validate().empty()) return err::kOutOfRange;
  cal_ = cfg.controller;
  node_.retune(cal_);
  ++stats_.writes_accepted;
  if (log_count_ == kWriteLog) {  // the runner did not drain: the oldest entry goes
    log_head_ = (log_head_ + 1) % kWriteLog;
    --log_count_;
    ++stats_.writes_unlogged;
  }
  log_[std::size_t((log_head_ + log_count_) % kWriteLog)] = CalWrite{node_.stats().ticks, pi, before, after};
  ++log_count_;
  return 0;
}

bool XcpSlave::pop_write(CalWrite& w) noexcept {
  if (log_count_ == 0) return false;
  w = log_[std::size_t(log_head_)];
  log_head_ = (log_head_ + 1) % kWriteLog;
  --log_count_;
  return true;
}

void XcpSlave::free_daq() noexcept {
  daq_ = {};
  odt_ = {};
  entry_ = {};
  n_daq_ = n_odt_ = n_entry_ = 0;
  ptr_daq_ = -1;
  alloc_ = Alloc::Free;
}

void XcpSlave::stop_all() noexcept {
  for (DaqList& d : daq_) d.running = d.selected = false;
}

void XcpSlave::command(const std::uint8_t* c, int len, Out& out) noexcept {
  ++stats_.commands;
  const std::uint8_t code = c[0];
  if (!connected_ && code != cmd::kConnect) return;  // the spec: a slave not connected is silent
  switch (code) {
    case cmd::kConnect: {
      connected_ = true;
      staged_param_ = -1;
      // RESOURCE: CAL/PAG and DAQ. COMM_MODE_BASIC: Intel, byte granularity, slave block
      // mode, GET_COMM_MODE_INFO available. MAX_CTO, MAX_DTO, protocol and transport layer 1.
      const std::uint8_t r[7] = {0x05, 0xC0, kMaxCto, kMaxDto, 0, 1, 1};
      return ok(out, r, 7);
    }
    case cmd::kDisconnect:
      stop_all();
      connected_ = false;
      return ok(out);
    case cmd::kGetStatus: {
      const std::uint8_t r[5] = {std::uint8_t(daq_running() ? 0x40 : 0x00), 0, 0, 0, 0};
      return ok(out, r, 5);
    }
    case cmd::kSynch: return error(out, err::kCmdSynch);
    case cmd::kGetCommModeInfo: {
      // No master block mode, no interleaving; driver version 1.0.
      const std::uint8_t r[7] = {0, 0, 0, 0, 0, 0, 0x10};
      return ok(out, r, 7);
    }
    case cmd::kSetMta:
      if (len < 8) return error(out, err::kCmdSyntax);
      if (c[3] != 0) return error(out, err::kOutOfRange);
      mta_ = u32(c + 4);
      return ok(out);
    case cmd::kUpload: {
      const int n = len >= 2 ? c[1] : -1;
      if (n < 1 || n > kMaxUpload) return error(out, err::kOutOfRange);
      return upload(mta_, n, out);
    }
    case cmd::kShortUpload: {
      if (len < 8) return error(out, err::kCmdSyntax);
      const int n = c[1];
      if (n < 1 || n > kMaxCto - 1 || c[3] != 0) return error(out, err::kOutOfRange);
      return upload(u32(c + 4), n, out);
    }
    case cmd::kDownload: {
      const int n = len >= 2 ? c[1] : -1;
      if (n < 1 || n > kMaxCto - 2 || len < 2 + n) return error(out, err::kOutOfRange);
      return download(c + 2, n, out);
    }
    case cmd::kGetDaqProcessorInfo: {
      // Dynamic configuration, prescaler; MAX_DAQ, one event channel, MIN_DAQ 0, DAQ_KEY_BYTE:
      // absolute ODT numbers, address extension free, default optimisation.
      const std::uint8_t r[7] = {0x03, kMaxDaqLists, 0, 1, 0, 0, 0x00};
      return ok(out, r, 7);
    }
    case cmd::kGetDaqResolutionInfo: {
      const std::uint8_t r[7] = {1, kMaxDto - 1, 1, kMaxDto - 1, 0, 0, 0};  // no timestamps
      return ok(out, r, 7);
    }
    case cmd::kGetDaqEventInfo: {
      if (len < 4 || u16(c + 2) != 0) return error(out, err::kOutOfRange);
      // DAQ only, any number of lists, no name, cycle 1 x 1 ms (unit 6), priority 0.
      const std::uint8_t r[6] = {0x04, 0xFF, 0, 1, 6, 0};
      return ok(out, r, 6);
    }
    case cmd::kFreeDaq:
      if (daq_running()) return error(out, err::kDaqActive);
      free_daq();
      return ok(out);
    case cmd::kAllocDaq: {
      if (len < 4) return error(out, err::kCmdSyntax);
      if (alloc_ != Alloc::Free || n_daq_ != 0) return error(out, err::kSequence);
      const int n = u16(c + 2);
      if (n > kMaxDaqLists) return error(out, err::kMemoryOverflow);
      n_daq_ = n;
      alloc_ = Alloc::Daq;
      return ok(out);
    }
    case cmd::kAllocOdt: {
      if (len < 5) return error(out, err::kCmdSyntax);
      if (alloc_ != Alloc::Daq && alloc_ != Alloc::Odt) return error(out, err::kSequence);
      const int d = u16(c + 2), n = c[4];
      if (d >= n_daq_ || daq_[std::size_t(d)].odts != 0) return error(out, err::kOutOfRange);
      if (n_odt_ + n > kMaxOdts) return error(out, err::kMemoryOverflow);
      daq_[std::size_t(d)].first_odt = std::uint8_t(n_odt_);
      daq_[std::size_t(d)].odts = std::uint8_t(n);
      n_odt_ += n;
      alloc_ = Alloc::Odt;
      return ok(out);
    }
    case cmd::kAllocOdtEntry: {
      if (len < 6) return error(out, err::kCmdSyntax);
      if (alloc_ != Alloc::Odt && alloc_ != Alloc::Entry) return error(out, err::kSequence);
      const int d = u16(c + 2), o = c[4], n = c[5];
      if (d >= n_daq_ || o >= daq_[std::size_t(d)].odts) return error(out, err::kOutOfRange);
      Odt& odt = odt_[std::size_t(daq_[std::size_t(d)].first_odt + o)];
      if (odt.entries != 0) return error(out, err::kOutOfRange);
      if (n_entry_ + n > kMaxEntries) return error(out, err::kMemoryOverflow);
      odt.first_entry = std::uint8_t(n_entry_);
      odt.entries = std::uint8_t(n);
      n_entry_ += n;
      alloc_ = Alloc::Entry;
      return ok(out);
    }
    case cmd::kSetDaqPtr: {
      if (len < 6) return error(out, err::kCmdSyntax);
      const int d = u16(c + 2), o = c[4], e = c[5];
      if (d >= n_daq_ || o >= daq_[std::size_t(d)].odts) return error(out, err::kOutOfRange);
      if (daq_[std::size_t(d)].running) return error(out, err::kDaqActive);
      const Odt& odt = odt_[std::size_t(daq_[std::size_t(d)].first_odt + o)];
      if (e >= odt.entries) return error(out, err::kOutOfRange);
      ptr_daq_ = d;
      ptr_entry_ = odt.first_entry + e;
      ptr_end_ = odt.first_entry + odt.entries;
      return ok(out);
    }
    case cmd::kWriteDaq: {
      if (len < 8) return error(out, err::kCmdSyntax);
      if (ptr_daq_ < 0 || ptr_entry_ >= ptr_end_) return error(out, err::kSequence);
      const int size = c[2];
      if (c[1] != 0xFF || size < 1 || size > kMaxDto - 1 || c[3] != 0) return error(out, err::kOutOfRange);
      const std::uint8_t* src = readable(u32(c + 4), size);
      if (src == nullptr) return error(out, err::kAccessDenied);
      entry_[std::size_t(ptr_entry_++)] = Entry{src, std::uint8_t(size)};
      return ok(out);
    }
    case cmd::kSetDaqListMode: {
      if (len < 8) return error(out, err::kCmdSyntax);
      const int d = u16(c + 2);
      if (d >= n_daq_) return error(out, err::kOutOfRange);
      if (c[1] != 0) return error(out, err::kModeNotValid);  // no alternating, STIM, timestamps, PID_OFF
      if (u16(c + 4) != 0 || c[6] == 0) return error(out, err::kOutOfRange);  // event 0; prescaler >= 1
      DaqList& l = daq_[std::size_t(d)];
      if (l.running) return error(out, err::kDaqActive);
      l.mode = c[1];
      l.prescaler = c[6];
      l.countdown = 0;
      return ok(out);
    }
    case cmd::kStartStopDaqList: {
      if (len < 4) return error(out, err::kCmdSyntax);
      const int mode = c[1], d = u16(c + 2);
      if (d >= n_daq_ || mode > 2) return error(out, err::kOutOfRange);
      DaqList& l = daq_[std::size_t(d)];
      if (mode != 0) {
        // Every ODT entry written (an unset one would send stale pointers), every ODT within
        // one frame.
        for (int o = 0; o < l.odts; ++o) {
          const Odt& odt = odt_[std::size_t(l.first_odt + o)];
          int bytes = 1;
          for (int e = 0; e < odt.entries; ++e) {
            const Entry& en = entry_[std::size_t(odt.first_entry + e)];
            if (en.src == nullptr) return error(out, err::kDaqConfig);
            bytes += en.size;
          }
          if (bytes > kMaxDto) return error(out, err::kDaqConfig);
        }
        if (l.odts == 0) return error(out, err::kDaqConfig);
      }
      if (mode == 0) l.running = l.selected = false;
      if (mode == 1) l.running = true, l.countdown = 0;
      if (mode == 2) l.selected = true;
      const std::uint8_t first_pid = l.first_odt;
      return ok(out, &first_pid, 1);
    }
    case cmd::kStartStopSynch: {
      if (len < 2 || c[1] > 2) return error(out, err::kOutOfRange);
      if (c[1] == 0) stop_all();
      for (DaqList& l : daq_) {
        if (!l.selected) continue;
        l.running = c[1] == 1;
        l.countdown = 0;
        l.selected = false;
      }
      return ok(out);
    }
    default: return error(out, err::kCmdUnknown);
  }
}

void XcpSlave::sample(const ControllerTick& t, Out& out) noexcept {
  const can::SensorFrame& s = node_.sample();
  const ControllerOutput& o = t.ctrl;
  Signals& g = sig_;
  g.tick = std::uint32_t(node_.stats().ticks);
  g.x1 = float(s.x1_m);
  g.p = float(s.p_pa);
  g.ref = float(node_.reference().x1_ref_m);
  g.x2_hat = float(o.x2_hat);
  g.x3 = float(o.x3);
  g.x3_err = float(o.x3_err);
  g.z1 = float(o.z1), g.z2 = float(o.z2), g.z3 = float(o.z3);
  g.V1 = float(o.V1), g.V2 = float(o.V2), g.s = float(o.s);
  g.Kl_hat = float(o.Kl_hat), g.Ml_hat = float(o.Ml_hat), g.Ll_hat = float(o.Ll_hat);
  g.Fc_hat = float(o.Fc_hat), g.p_eq_std = float(o.p_eq_std);
  g.faults = t.active;
  g.w = std::int8_t(o.w_law);
  g.supply = t.cmd.supply, g.exhaust = t.cmd.exhaust;
  g.law = std::uint8_t(o.law), g.reason = std::uint8_t(o.reason), g.iv_mode = std::uint8_t(o.mode);
  g.timing_limited = o.timing_limited;
  g.safe = t.safe, g.enabled = t.enabled;
  g.type = std::uint8_t(node_.active_type());

  for (int d = 0; d < n_daq_; ++d) {
    DaqList& l = daq_[std::size_t(d)];
    if (!l.running) continue;
    if (l.countdown > 0) {
      --l.countdown;
      continue;
    }
    l.countdown = std::uint8_t(l.prescaler - 1);
    for (int j = 0; j < l.odts && out.n < int(out.frame.size()); ++j) {
      const Odt& odt = odt_[std::size_t(l.first_odt + j)];
      TxFrame& f = out.frame[std::size_t(out.n++)];
      f.id = dto_;
      f.data[0] = std::uint8_t(l.first_odt + j);  // absolute ODT number = PID
      int n = 1;
      for (int e = 0; e < odt.entries; ++e) {
        const Entry& en = entry_[std::size_t(odt.first_entry + e)];
        std::memcpy(f.data + n, en.src, en.size);
        n += en.size;
      }
      f.dlc = std::uint8_t(n);
      ++stats_.daq_frames;
    }
  }
}

}  // namespace clutchctl::node::xcp
