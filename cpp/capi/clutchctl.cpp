// The C interface of clutchctl.h over clutchctl::Controller. Every entry point is noexcept and
// catches what the configure-time C++ code throws; the tick is the C++ tick, one call deep.
#include "capi/clutchctl.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "controller/controller.hpp"

struct clutchctl_controller {
  clutchctl::Controller c;
};

namespace {

using namespace clutchctl;

// Fixed storage: recording a message allocates nothing, so even the out-of-memory path can.
thread_local char g_error[512] = "";

clutchctl_status fail(clutchctl_status s, const char* fmt, ...) noexcept {
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(g_error, sizeof g_error, fmt, ap);
  va_end(ap);
  return s;
}

enum class SetResult { Set, Unknown, Refused };

// Writes v into the field `name` (dotted: "gains.k") of a parameter struct, through its
// for_each_field visitor; `why` says what a refused value lacks. Limits are left to validate().
template <class S> SetResult set_field(S& s, const std::string& name, double v, const char*& why) {
  SetResult r = SetResult::Unknown;
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    if (r != SetResult::Unknown) return;
    const std::size_t n = std::strlen(f.name);
    if constexpr (std::is_class_v<V>) {
      if (name.compare(0, n, f.name) == 0 && name.size() > n && name[n] == '.')
        r = set_field(s.*mp, name.substr(n + 1), v, why);
    } else if (name == f.name) {
      r = SetResult::Refused;
      if constexpr (std::is_enum_v<V>) {
        why = "is chosen by the controller argument, not as a parameter";
      } else if constexpr (std::is_same_v<V, bool>) {
        if (v == 0.0 || v == 1.0) s.*mp = v == 1.0, r = SetResult::Set;
        else why = "is a bool: 0 or 1";
      } else if constexpr (std::is_integral_v<V>) {
        if (std::floor(v) == v && std::fabs(v) <= double(std::numeric_limits<V>::max()))
          s.*mp = static_cast<V>(v), r = SetResult::Set;
        else why = "is an integer";
      } else {
        s.*mp = v, r = SetResult::Set;
      }
    }
  });
  return r;
}

clutchctl_status create(int valveset, const char* controller, const clutchctl_param* params,
                        size_t n_params, clutchctl_controller** out) {
  ControllerType type{};
  if (!parse_controller_type(controller, type))  // the names: controller/controller.hpp
    return fail(CLUTCHCTL_ERR_ARGUMENT, "controller must be %s, got \"%s\"", controller_type_choices().c_str(),
                controller);
  if (valveset != 1 && valveset != 2)
    return fail(CLUTCHCTL_ERR_ARGUMENT, "valveset must be 1 or 2 (got %d)", valveset);
  ControllerParams cp = valveset_controller(valveset, type);
  for (size_t i = 0; i < n_params; ++i) {
    const clutchctl_param& q = params[i];
    if (!q.name) return fail(CLUTCHCTL_ERR_ARGUMENT, "parameter %zu has no name", i);
    const char* why = "";
    switch (set_field(cp, q.name, q.value, why)) {
      case SetResult::Set: break;
      case SetResult::Unknown:
        return fail(CLUTCHCTL_ERR_PARAMETER, "unknown parameter \"%s\" (names as in docs/PARAMETERS.md)", q.name);
      case SetResult::Refused:
        return fail(CLUTCHCTL_ERR_PARAMETER, "parameter \"%s\" %s (got %g)", q.name, why, q.value);
    }
  }
  const std::string bad = cp.validate();
  if (!bad.empty()) return fail(CLUTCHCTL_ERR_PARAMETER, "%s", bad.c_str());
  *out = new clutchctl_controller{Controller(cp)};
  return CLUTCHCTL_OK;
}

}  // namespace

extern "C" {

clutchctl_status clutchctl_create(int valveset, const char* controller, const clutchctl_param* params,
                                  size_t n_params, clutchctl_controller** out) noexcept {
  if (!out) return fail(CLUTCHCTL_ERR_ARGUMENT, "out is NULL");
  *out = nullptr;
  if (!controller) return fail(CLUTCHCTL_ERR_ARGUMENT, "controller is NULL");
  if (n_params && !params) return fail(CLUTCHCTL_ERR_ARGUMENT, "params is NULL with n_params = %zu", n_params);
  try {
    return create(valveset, controller, params, n_params, out);
  } catch (const std::bad_alloc&) {
    return fail(CLUTCHCTL_ERR_MEMORY, "out of memory");
  } catch (const std::invalid_argument& e) {
    return fail(CLUTCHCTL_ERR_PARAMETER, "%s", e.what());
  } catch (const std::exception& e) {
    return fail(CLUTCHCTL_ERR_INTERNAL, "%s", e.what());
  } catch (...) {
    return fail(CLUTCHCTL_ERR_INTERNAL, "unknown C++ exception");
  }
}

clutchctl_status clutchctl_tick(clutchctl_controller* c, double x1, double p, double x1_ref,
                                clutchctl_command* out) noexcept {
  if (!c || !out) return fail(CLUTCHCTL_ERR_ARGUMENT, "clutchctl_tick: handle or output is NULL");
  ControllerInput in;
  in.x1 = x1;
  in.p = p;
  in.x1_ref = x1_ref;
  const ControllerOutput o = c->c.step(in);
  out->supply = o.cmd.supply;
  out->exhaust = o.cmd.exhaust;
  out->w = o.cmd.w();
  out->law = static_cast<int>(o.law);
  out->reason = static_cast<int>(o.reason);
  out->timing_limited = o.timing_limited;
  out->x2_hat = o.x2_hat;
  return CLUTCHCTL_OK;
}

clutchctl_status clutchctl_reset(clutchctl_controller* c) noexcept {
  if (!c) return fail(CLUTCHCTL_ERR_ARGUMENT, "clutchctl_reset: handle is NULL");
  c->c.reset();
  return CLUTCHCTL_OK;
}

void clutchctl_destroy(clutchctl_controller* c) noexcept { delete c; }

double clutchctl_period(const clutchctl_controller* c) noexcept { return c ? c->c.params().period : 0.0; }

const char* clutchctl_last_error(void) noexcept { return g_error; }

const char* clutchctl_status_string(clutchctl_status s) noexcept {
  switch (s) {
    case CLUTCHCTL_OK: return "ok";
    case CLUTCHCTL_ERR_ARGUMENT: return "bad argument";
    case CLUTCHCTL_ERR_PARAMETER: return "bad parameter";
    case CLUTCHCTL_ERR_MEMORY: return "out of memory";
    case CLUTCHCTL_ERR_INTERNAL: return "internal error";
  }
  return "unknown status";
}

}  // extern "C"
