// _core.node.XcpSlave: the XCP-on-CAN slave of the controller node (cpp/node/xcp.hpp) and its
// A2L (cpp/node/a2l.hpp), for the Python bridge (clutchctl.xcp) and the tests. Frames are
// (id, bytes).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "node/a2l.hpp"
#include "node/xcp.hpp"

namespace py = pybind11;
using namespace clutchctl;
using namespace clutchctl::node;

namespace {

py::list frames(const xcp::Out& out) {
  py::list l;
  for (int i = 0; i < out.n; ++i) {
    const TxFrame& f = out.frame[std::size_t(i)];
    l.append(py::make_tuple(f.id, py::bytes(reinterpret_cast<const char*>(f.data), f.dlc)));
  }
  return l;
}

}  // namespace

void register_xcp(py::module_& n) {
  n.attr("XCP_CRO_ID") = xcp::kCroId;
  n.attr("XCP_DTO_ID") = xcp::kDtoId;
  py::class_<xcp::XcpSlave>(n, "XcpSlave", "XCP on CAN slave of a ControllerNode (cpp/node/xcp.hpp, docs/XCP.md)")
      .def(py::init<ControllerNode&, std::uint32_t, std::uint32_t>(), py::arg("node"),
           py::arg("cro_id") = xcp::kCroId, py::arg("dto_id") = xcp::kDtoId, py::keep_alive<1, 2>())
      .def("on_frame", [](xcp::XcpSlave& s, std::uint32_t id, const py::bytes& data) {
        const std::string b = data;
        if (b.size() > 8) throw std::invalid_argument("a classic CAN frame has at most 8 data bytes");
        std::uint8_t d[8] = {};
        std::memcpy(d, b.data(), b.size());
        return s.on_frame(id, d, static_cast<std::uint8_t>(b.size()));
      }, py::arg("can_id"), py::arg("data"), "queue a frame if it is the CRO (True), else False")
      .def("service", [](xcp::XcpSlave& s) {
        xcp::Out out;
        s.service(out);
        return frames(out);
      }, "answer the queued commands (call between ticks): [(id, bytes)]")
      .def("sample", [](xcp::XcpSlave& s, const ControllerTick& t) {
        xcp::Out out;
        s.sample(t, out);
        return frames(out);
      }, py::arg("tick"), "after the node's tick: the signals updated, the DAQ frames [(id, bytes)]")
      .def("pop_writes", [](xcp::XcpSlave& s) {
        py::list l;
        xcp::CalWrite w;
        while (s.pop_write(w)) {
          py::dict d;
          d["tick"] = w.tick;
          d["name"] = s.params()[std::size_t(w.param)].name;
          d["before"] = w.before;
          d["after"] = w.after;
          l.append(d);
        }
        return l;
      }, "the accepted calibration writes since the last call, oldest first")
      .def_property_readonly("params", [](const xcp::XcpSlave& s) {
        py::list l;
        for (const xcp::ParamInfo& p : s.params()) {
          py::dict d;
          d["name"] = p.name;
          d["unit"] = p.field.unit;
          d["min"] = p.field.min;
          d["max"] = p.field.max;
          d["address"] = p.address;
          d["type"] = xcp::a2l_type(p.type);
          d["size"] = xcp::type_size(p.type);
          d["live"] = p.live;
          d["doc"] = p.field.doc;
          l.append(d);
        }
        return l;
      }, "the calibration table: every leaf of ControllerParams")
      .def_property_readonly_static("signals", [](const py::object&) {
        py::list l;
        for (const xcp::SignalInfo& s : xcp::signals()) {
          py::dict d;
          d["name"] = s.name;
          d["unit"] = s.unit;
          d["address"] = s.address;
          d["type"] = xcp::a2l_type(s.type);
          d["size"] = xcp::type_size(s.type);
          d["doc"] = s.doc;
          l.append(d);
        }
        return l;
      }, "the measurement table")
      .def_property_readonly("stats", [](const xcp::XcpSlave& s) {
        const xcp::XcpStats& x = s.stats();
        py::dict d;
        d["commands"] = x.commands;
        d["errors"] = x.errors;
        d["dropped_commands"] = x.dropped_commands;
        d["writes_accepted"] = x.writes_accepted;
        d["writes_refused"] = x.writes_refused;
        d["writes_unlogged"] = x.writes_unlogged;
        d["daq_frames"] = x.daq_frames;
        return d;
      })
      .def_property_readonly("connected", &xcp::XcpSlave::connected)
      .def_property_readonly("daq_running", &xcp::XcpSlave::daq_running)
      .def_property_readonly("cro_id", &xcp::XcpSlave::cro_id)
      .def_property_readonly("dto_id", &xcp::XcpSlave::dto_id)
      .def("a2l", [](const xcp::XcpSlave& s, const std::string& version, std::uint32_t bitrate) {
        xcp::A2lOptions o;
        o.version = version;
        o.bitrate = bitrate;
        return xcp::a2l_text(s, o);
      }, py::arg("version") = "", py::arg("bitrate") = 1000000, "the A2L text (cpp/node/a2l.hpp)");
}
