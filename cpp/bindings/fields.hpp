// Parameter structs in Python from their visitors (model/fields.hpp): one property per field
// with the docstring "doc [unit], limits", T.fields() and a repr naming every field. Shared by
// module.cpp and plant_options.cpp.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "model/fields.hpp"

namespace clutchctl::bindings {

namespace py = pybind11;

// "doc [unit], limits": a field's docstring, from its visitor entry.
template <class V> std::string field_doc(const FieldInfo& f) {
  std::string d = f.doc;
  if (*f.unit) d += std::string(" [") + f.unit + "]";
  const std::string rule = rule_text_for<V>(f);
  if (!rule.empty()) d += ", " + rule;
  return d;
}

template <class V> const char* field_kind() {
  if constexpr (std::is_same_v<V, bool>) return "bool";
  else if constexpr (std::is_enum_v<V>) return "enum";
  else if constexpr (std::is_integral_v<V>) return "int";
  else if constexpr (std::is_floating_point_v<V>) return "float";
  else return "struct";
}

// A value in a repr: enums by name (ControllerType.COMBINED), everything else by its own repr.
inline std::string value_repr(py::handle v) {
  if (py::hasattr(py::type::handle_of(v), "__members__")) return py::str(v);
  return py::repr(v);
}

// "Name(a=1, b=2)" on one line while it is short, else one field per line with the nested
// reprs indented, so that a whole ControllerParams reads like its TOML.
inline std::string join_repr(const std::string& name, const std::vector<std::pair<std::string, std::string>>& fields) {
  std::string line = name + "(";
  for (std::size_t i = 0; i < fields.size(); ++i) line += (i ? ", " : "") + fields[i].first + "=" + fields[i].second;
  line += ")";
  if (line.size() <= 100 && line.find('\n') == std::string::npos) return line;
  std::string out = name + "(\n";
  for (const auto& [key, value] : fields) {
    std::string v;
    for (char ch : value) v += ch == '\n' ? std::string("\n    ") : std::string(1, ch);
    out += "    " + key + "=" + v + ",\n";
  }
  return out + ")";
}

// A repr from the class's properties, in declaration order: for output structs without a
// visitor, such as ControllerOutput (`.def("__repr__", &properties_repr)`).
inline std::string properties_repr(py::object self) {
  std::vector<std::pair<std::string, std::string>> fields;
  const py::object property = py::module_::import("builtins").attr("property");
  for (auto item : py::type::handle_of(self).attr("__dict__").attr("items")()) {
    const auto kv = item.cast<py::tuple>();
    if (py::isinstance(kv[1], property))
      fields.emplace_back(kv[0].cast<std::string>(), value_repr(self.attr(kv[0])));
  }
  return join_repr(py::type::handle_of(self).attr("__name__").cast<std::string>(), fields);
}

// Every field of T as a read-write property with its docstring, and T.fields(): the visitor's
// descriptions as a list of dicts (the harness and the docs/PARAMETERS.md generator read it).
template <class T, class... O> void def_fields(py::class_<T, O...>& c) {
  T::for_each_field([&](const FieldInfo& f, auto mp) {
    c.def_readwrite(f.name, mp, field_doc<member_t<decltype(mp)>>(f).c_str());
  });
  c.def_static("fields", [] {
    py::list out;
    T::for_each_field([&](const FieldInfo& f, auto mp) {
      using V = member_t<decltype(mp)>;
      py::dict d;
      d["name"] = f.name;
      d["unit"] = f.unit;
      d["doc"] = f.doc;
      d["kind"] = field_kind<V>();
      if constexpr (std::is_class_v<V>) d["type"] = py::type::of<V>();
      else if constexpr (std::is_enum_v<V>) d["type"] = py::type::of(py::cast(V{}));
      else d["type"] = py::none();
      d["min"] = f.min;
      d["max"] = f.max;
      d["min_inclusive"] = !f.min_open();
      d["max_inclusive"] = !f.max_open();
      d["nan_ok"] = f.nan_ok();
      d["ablation"] = f.ablation();
      d["limits"] = rule_text_for<V>(f);
      d["key"] = f.key ? py::object(py::str(f.key)) : py::object(py::none());
      d["key_scale"] = f.key_scale;
      d["key_unit"] = f.key_unit;
      out.append(d);
    });
    return out;
  }, "Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', "
     "'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, "
     "max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), "
     "key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).");
  c.def("__repr__", [](py::object self) {
    std::vector<std::pair<std::string, std::string>> fields;
    T::for_each_field([&](const FieldInfo& f, auto) { fields.emplace_back(f.name, value_repr(self.attr(f.name))); });
    return join_repr(py::type::handle_of(self).attr("__name__").cast<std::string>(), fields);
  });
}

inline constexpr const char* kValidateDoc = "'' if valid, else a message naming the first bad field";

// A parameter class: default constructor, its fields, and validate() when it takes no argument
// (else the caller binds it).
template <class T> py::class_<T> def_params(py::module_& m, const char* name, const char* doc) {
  py::class_<T> c(m, name, doc);
  c.def(py::init<>());
  def_fields(c);
  if constexpr (has_plain_validate<T>::value) c.def("validate", &T::validate, kValidateDoc);
  return c;
}

}  // namespace clutchctl::bindings
