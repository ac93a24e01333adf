// One description per parameter field: name, unit, limits and doc, given once by the struct's
// static for_each_field visitor and read by validate(), clutchd's configuration keys, the Python
// bindings and the generated docs/PARAMETERS.md. Configure time only (allocates); nothing here
// is used by the 1 ms path.
#pragma once

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <type_traits>

namespace clutchctl {

struct FieldInfo {
  // kCheckedByParent: a nested struct the parent's validate() checks in its own code (the
  // struct's limits need the parent's values), skipped by validate_fields. kAblation: a bool
  // that switches a part off for an ablation (the evaluation's IV-<name> controllers read it).
  enum Flags : unsigned { kMinOpen = 1, kMaxOpen = 2, kNanOk = 4, kCheckedByParent = 8, kAblation = 16 };
  const char* name;
  const char* unit;  // SI; "" when dimensionless
  double min;        // limits on the value (enums: on the underlying integer)
  double max;
  unsigned flags;
  const char* doc;
  const char* rule;  // replaces the "must be ..." text made from the limits; nullptr: made
  // A configuration key of its own (clutchd's node keys, field::keyed): the full key when it is
  // not "<table>.<name>", and the factor from the key's unit to the field's (ms: 1e-3).
  const char* key = nullptr;
  double key_scale = 1.0;
  const char* key_unit = "";

  bool min_open() const noexcept { return flags & kMinOpen; }
  bool max_open() const noexcept { return flags & kMaxOpen; }
  bool nan_ok() const noexcept { return flags & kNanOk; }
  bool ablation() const noexcept { return flags & kAblation; }
};

// Constructors for the common kinds of limits (the visitors read as a table with them).
namespace field {
inline constexpr double kNoLimit = std::numeric_limits<double>::infinity();
constexpr FieldInfo positive(const char* n, const char* unit, const char* doc) {
  return {n, unit, 0.0, kNoLimit, FieldInfo::kMinOpen, doc, nullptr};
}
constexpr FieldInfo nonneg(const char* n, const char* unit, const char* doc) {
  return {n, unit, 0.0, kNoLimit, 0, doc, nullptr};
}
constexpr FieldInfo finite(const char* n, const char* unit, const char* doc) {
  return {n, unit, -kNoLimit, kNoLimit, 0, doc, nullptr};
}
constexpr FieldInfo range(const char* n, const char* unit, double lo, double hi, const char* doc,
                          unsigned flags = 0, const char* rule = nullptr) {
  return {n, unit, lo, hi, flags, doc, rule};
}
// A bool, an unbounded integer, or a nested parameter struct (checked by its own validate()).
constexpr FieldInfo plain(const char* n, const char* doc, unsigned flags = 0) {
  return {n, "", -kNoLimit, kNoLimit, flags, doc, nullptr};
}
// The field under the configuration key `key`, whose value is in `unit` (`scale` of the
// field's unit per unit of the key: "ms" with 1e-3 for a field in s).
constexpr FieldInfo keyed(FieldInfo f, const char* key, double scale = 1.0, const char* unit = "") {
  f.key = key;
  f.key_scale = scale;
  f.key_unit = unit;
  return f;
}
}  // namespace field

// Parameter structs define `template <class F> static void for_each_field(F&& fn)`, calling
// fn(FieldInfo, &Struct::member) once per member.
// The member type a member pointer of for_each_field points at.
template <class P> struct member_of;
template <class S, class V> struct member_of<V S::*> { using type = V; };
template <class P> using member_t = typename member_of<std::decay_t<P>>::type;
// Whether a nested struct validates itself without arguments.
template <class T, class = void> struct has_plain_validate : std::false_type {};
template <class T>
struct has_plain_validate<T, std::void_t<decltype(std::declval<const T&>().validate())>> : std::true_type {};

namespace detail {
inline std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}
template <class V> double as_double(V v) noexcept {
  if constexpr (std::is_enum_v<V>) return double(static_cast<std::underlying_type_t<V>>(v));
  else return double(v);
}
template <class V> std::string got(V v) {
  if constexpr (std::is_same_v<V, bool>) return v ? "true" : "false";
  else if constexpr (std::is_enum_v<V>) return std::to_string(static_cast<long long>(as_double(v)));
  else if constexpr (std::is_floating_point_v<V>) {
    // %f would print 5e-324 as 0.000000 and 1e308 with 309 digits.
    const double a = std::fabs(double(v));
    if (a != 0.0 && (a < 1e-3 || a >= 1e9)) {
      char b[32];
      std::snprintf(b, sizeof b, "%.6g", double(v));
      return b;
    }
    return std::to_string(v);
  } else return std::to_string(v);
}
}  // namespace detail

// What a field must be, in words: "positive and finite", "in [0, 10] s", ... ("" for none).
inline std::string rule_text(const FieldInfo& f) {
  if (f.rule) return f.rule;
  const bool lo = std::isfinite(f.min), hi = std::isfinite(f.max);
  const std::string unit = *f.unit ? std::string(" ") + f.unit : std::string();
  if (lo && hi)
    return std::string("in ") + (f.min_open() ? "(" : "[") + detail::num(f.min) + ", " +
           detail::num(f.max) + (f.max_open() ? ")" : "]") + unit;
  if (lo && f.min == 0.0) return f.min_open() ? "positive and finite" : "non-negative and finite";
  if (lo) return (f.min_open() ? "above " : "at least ") + detail::num(f.min) + unit;
  if (hi) return (f.max_open() ? "below " : "at most ") + detail::num(f.max) + unit;
  return "finite";
}

// The rule as it applies to a member type: bools, nested structs and unbounded integers have
// none of their own.
template <class V> std::string rule_text_for(const FieldInfo& f) {
  if constexpr (std::is_same_v<V, bool> || std::is_class_v<V>) return {};
  else if constexpr (std::is_integral_v<V>)
    return f.rule || std::isfinite(f.min) || std::isfinite(f.max) ? rule_text(f) : std::string();
  else return rule_text(f);
}

template <class V> bool within(const FieldInfo& f, V v) noexcept {
  if constexpr (std::is_same_v<V, bool>) return true;
  else {
    const double x = detail::as_double(v);
    if (std::isnan(x)) return f.nan_ok();
    if (!std::isfinite(x)) return false;
    if (f.min_open() ? !(x > f.min) : !(x >= f.min)) return false;
    return f.max_open() ? x < f.max : x <= f.max;
  }
}

// "<name> must be <rule> (got <value>)": the wording every validate() uses.
inline std::string must_be(const std::string& name, const std::string& rule, const std::string& value) {
  return name + " must be " + rule + " (got " + value + ")";
}
inline std::string must_be(const std::string& name, const std::string& rule, double value) {
  return must_be(name, rule, std::to_string(value));
}

// The per-field part of validate(): the first field outside its limits, named prefix + field
// ("" when all are within). A nested struct is checked by its own validate(), named
// "<field>.<its message>".
template <class T> std::string validate_fields(const T& obj, const std::string& prefix = {}) {
  std::string err;
  T::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    if (!err.empty() || (f.flags & FieldInfo::kCheckedByParent)) return;
    const V& v = obj.*mp;
    if constexpr (std::is_class_v<V>) {
      if constexpr (has_plain_validate<V>::value) {
        const std::string e = v.validate();
        if (!e.empty()) err = prefix + f.name + "." + e;
      }
    } else if (!within(f, v)) {
      err = must_be(prefix + f.name, rule_text(f), detail::got(v));
    }
  });
  return err;
}

}  // namespace clutchctl
