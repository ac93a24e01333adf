// Every leaf field of a parameter struct as one FMI variable: the dotted path of its visitor
// names ("model.Kl", "gains.k"; docs/PARAMETERS.md and clutchd use the same), its unit, limits
// and doc, and a getter / setter through double. Built once at configure time (allocates); the
// 1 ms path never sees it.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "model/fields.hpp"

namespace clutchctl::fmu {

enum class VarType : std::uint8_t { Real, Integer, Boolean };

template <class P> struct Leaf {
  std::string name;
  std::string unit, doc;
  VarType type = VarType::Real;
  double min = -field::kNoLimit, max = field::kNoLimit;  // inclusive; infinite: none
  bool nan_ok = false;
  std::function<double(const P&)> get;
  std::function<void(P&, double)> set;
};

template <class V> constexpr VarType var_type() {
  if constexpr (std::is_same_v<V, bool>) return VarType::Boolean;
  else if constexpr (std::is_floating_point_v<V>) return VarType::Real;
  else return VarType::Integer;  // int, uint64 seed, enums
}

template <class V> V from_double(double v) {
  if constexpr (std::is_same_v<V, bool>) return v != 0.0;
  else if constexpr (std::is_enum_v<V>) return static_cast<V>(static_cast<std::underlying_type_t<V>>(v));
  else return static_cast<V>(v);
}

// Leaves of S (reached from P by get) in declaration order, nested structs expanded in place
// (the order of docs/PARAMETERS.md). skip: top-level names the FMU gives a variable of its own.
template <class P, class S, class Get>
void add_leaves(std::vector<Leaf<P>>& out, const std::string& prefix, Get get,
                const std::vector<std::string>& skip = {}) {
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    const std::string name = prefix + f.name;
    for (const std::string& s : skip)
      if (s == name) return;
    if constexpr (std::is_class_v<V>) {
      add_leaves<P, V>(out, name + ".", [get, mp](const P& p) -> const V& { return get(p).*mp; });
    } else {
      Leaf<P> l;
      l.name = name;
      l.unit = f.unit;
      l.doc = f.doc;
      l.type = var_type<V>();
      l.nan_ok = f.nan_ok();
      // FMI Integers are 32 bits: the unbounded integers (the seed) get that range.
      constexpr double kInt = std::numeric_limits<std::int32_t>::max();
      l.min = l.type == VarType::Integer ? std::max(f.min, std::is_unsigned_v<V> ? 0.0 : -kInt) : f.min;
      l.max = l.type == VarType::Integer ? std::min(f.max, kInt) : f.max;
      l.get = [get, mp](const P& p) { return detail::as_double(get(p).*mp); };
      // One getter chain for both: p is not const here, only the chain's view of it.
      l.set = [get, mp](P& p, double v) { const_cast<V&>(get(p).*mp) = from_double<V>(v); };
      out.push_back(std::move(l));
    }
  });
}

template <class P> std::vector<Leaf<P>> leaves_of(const std::vector<std::string>& skip) {
  std::vector<Leaf<P>> out;
  add_leaves<P, P>(out, "", [](const P& p) -> const P& { return p; }, skip);
  return out;
}

}  // namespace clutchctl::fmu
