#include "node/a2l.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

namespace clutchctl::node::xcp {

namespace {

std::string hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%X", v);
  return b;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// A2L strings: a double quote is written twice.
std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// An identifier from a unit: "1/s" -> "CM_1_per_s", "" -> "CM_1".
std::string compu_name(const std::string& unit) {
  if (unit.empty()) return "CM_1";
  std::string n = "CM_";
  for (char c : unit) {
    if (c == '/') n += "_per_";
    else if (c == '^') n += "_pow";
    else if (std::isalnum(static_cast<unsigned char>(c))) n += c;
    else n += '_';
  }
  return n;
}

// The type's own range, for limits the registry leaves open.
void type_range(Type t, double& lo, double& hi) {
  switch (t) {
    case Type::U8: lo = 0, hi = 255; return;
    case Type::I8: lo = -128, hi = 127; return;
    case Type::U16: lo = 0, hi = 65535; return;
    case Type::I16: lo = -32768, hi = 32767; return;
    case Type::U32: lo = 0, hi = 4294967295.0; return;
    case Type::I32: lo = -2147483648.0, hi = 2147483647.0; return;
    case Type::U64: lo = 0, hi = 1.8446744073709552e19; return;
    case Type::I64: lo = -9.2233720368547758e18, hi = 9.2233720368547758e18; return;
    case Type::F32: lo = -3.4028234663852886e38, hi = 3.4028234663852886e38; return;
    case Type::F64: lo = -std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::max(); return;
  }
}

std::string record_layout(Type t) { return std::string("RL_") + a2l_type(t); }

}  // namespace

std::string a2l_text(const XcpSlave& slave, const A2lOptions& opt) {
  std::ostringstream a;
  std::set<std::string> units;
  std::set<Type> layouts;
  a << "ASAP2_VERSION 1 71\n";
  a << "/begin PROJECT " << opt.project << " " << quoted("electropneumatic clutch actuator controller") << "\n";
  a << "  /begin HEADER " << quoted("generated from the parameter registry and the signal list; docs/XCP.md")
    << "\n    VERSION " << quoted(opt.version.empty() ? "unknown" : opt.version) << "\n  /end HEADER\n";
  a << "  /begin MODULE " << opt.module << " " << quoted("the controller node, XCP on CAN") << "\n";
  a << "    /begin MOD_COMMON " << quoted("") << "\n      BYTE_ORDER MSB_LAST\n      ALIGNMENT_BYTE 1\n"
    << "      ALIGNMENT_WORD 1\n      ALIGNMENT_LONG 1\n      ALIGNMENT_FLOAT32_IEEE 1\n"
    << "      ALIGNMENT_FLOAT64_IEEE 1\n    /end MOD_COMMON\n";

  // What the slave answers (node/xcp.cpp): the A2L must not promise more.
  a << "    /begin IF_DATA XCP\n";
  a << "      /begin PROTOCOL_LAYER\n        0x0100 2000 2000 0 0 0 0 0 " << kMaxCto << " " << kMaxDto
    << "\n        BYTE_ORDER_MSB_LAST\n        ADDRESS_GRANULARITY_BYTE\n"
    << "        OPTIONAL_CMD GET_COMM_MODE_INFO\n        OPTIONAL_CMD SET_MTA\n        OPTIONAL_CMD UPLOAD\n"
    << "        OPTIONAL_CMD SHORT_UPLOAD\n        OPTIONAL_CMD DOWNLOAD\n"
    << "        OPTIONAL_CMD SET_DAQ_PTR\n        OPTIONAL_CMD WRITE_DAQ\n        OPTIONAL_CMD SET_DAQ_LIST_MODE\n"
    << "        OPTIONAL_CMD START_STOP_DAQ_LIST\n        OPTIONAL_CMD START_STOP_SYNCH\n"
    << "        OPTIONAL_CMD GET_DAQ_PROCESSOR_INFO\n        OPTIONAL_CMD GET_DAQ_RESOLUTION_INFO\n"
    << "        OPTIONAL_CMD GET_DAQ_EVENT_INFO\n        OPTIONAL_CMD FREE_DAQ\n        OPTIONAL_CMD ALLOC_DAQ\n"
    << "        OPTIONAL_CMD ALLOC_ODT\n        OPTIONAL_CMD ALLOC_ODT_ENTRY\n"
    << "        COMMUNICATION_MODE_SUPPORTED BLOCK SLAVE\n      /end PROTOCOL_LAYER\n";
  a << "      /begin DAQ\n        DYNAMIC " << kMaxDaqLists << " 1 0 OPTIMISATION_TYPE_DEFAULT ADDRESS_EXTENSION_FREE"
    << " IDENTIFICATION_FIELD_TYPE_ABSOLUTE GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE " << (kMaxDto - 1)
    << " NO_OVERLOAD_INDICATION\n        PRESCALER_SUPPORTED\n"
    << "        /begin EVENT " << quoted("tick_1ms") << " " << quoted("tick")
    << " 0 DAQ 0xFF 1 6 0 /end EVENT\n      /end DAQ\n";
  a << "      /begin XCP_ON_CAN\n        0x0100\n        CAN_ID_MASTER " << hex(slave.cro_id())
    << "\n        CAN_ID_SLAVE " << hex(slave.dto_id()) << "\n        BAUDRATE " << opt.bitrate
    << "\n      /end XCP_ON_CAN\n";
  a << "    /end IF_DATA\n";

  for (const SignalInfo& s : signals()) {
    units.insert(s.unit);
    a << "    /begin MEASUREMENT " << s.name << " " << quoted(s.doc) << "\n      " << a2l_type(s.type) << " "
      << compu_name(s.unit) << " 0 0 " << num(s.lo) << " " << num(s.hi) << "\n      ECU_ADDRESS " << hex(s.address)
      << "\n    /end MEASUREMENT\n";
  }
  for (const ParamInfo& p : slave.params()) {
    units.insert(p.field.unit);
    layouts.insert(p.type);
    double lo = 0, hi = 0;
    type_range(p.type, lo, hi);
    if (std::isfinite(p.field.min)) lo = p.field.min;
    if (std::isfinite(p.field.max)) hi = p.field.max;
    std::string doc = p.field.doc;
    if (!p.live) doc += " (read only while the node runs)";
    a << "    /begin CHARACTERISTIC " << p.name << " " << quoted(doc) << "\n      VALUE " << hex(p.address) << " "
      << record_layout(p.type) << " 0 " << compu_name(p.field.unit) << " " << num(lo) << " " << num(hi) << "\n";
    if (!p.live) a << "      READ_ONLY\n";
    a << "    /end CHARACTERISTIC\n";
  }
  for (const std::string& u : units)
    a << "    /begin COMPU_METHOD " << compu_name(u) << " " << quoted(u.empty() ? "dimensionless" : u)
      << "\n      IDENTICAL \"%12.6\" " << quoted(u) << "\n    /end COMPU_METHOD\n";
  for (Type t : layouts)
    a << "    /begin RECORD_LAYOUT " << record_layout(t) << "\n      FNC_VALUES 1 " << a2l_type(t)
      << " COLUMN_DIR DIRECT\n    /end RECORD_LAYOUT\n";
  a << "  /end MODULE\n/end PROJECT\n";
  return a.str();
}

}  // namespace clutchctl::node::xcp
