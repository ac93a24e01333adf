// The FMI 2.0 co-simulation C interface of clutchctl_fmu.so over fmu::Instance. No exception
// crosses it: every function catches, logs through the importer's logger and returns fmi2Error.
// Also exports clutchctl_fmu_describe, which clutchctl.fmu calls (ctypes) to write the model
// description from the very tables this library steps with.
#include <cstdio>
#include <memory>
#include <string>

#include "fmu/fmi2/fmi2Functions.h"
#include "fmu/instance.hpp"

using clutchctl::fmu::Instance;
using clutchctl::fmu::Kind;
using clutchctl::fmu::VarType;

namespace {

struct Component {
  Instance inst;
  std::string name;
  fmi2CallbackFunctions cb{};
};

// Errors go to the importer's logger whatever fmi2SetDebugLogging said (FMI 2.0 leaves that to
// the FMU): a refused call with no reason would be worse. Two C strings: nothing allocates.
void log(const fmi2CallbackFunctions& cb, const char* name, const char* fn, const char* msg) noexcept {
  if (cb.logger) cb.logger(cb.componentEnvironment, name, fmi2Error, "logStatusError", "%s: %s", fn, msg);
}
void log(const Component* c, const char* fn, const char* msg) noexcept {
  if (c) log(c->cb, c->name.c_str(), fn, msg);
}

// Runs f (returning "" or an error message) with every exception turned into fmi2Error.
template <class F> fmi2Status guard(fmi2Component comp, const char* fn, F&& f) noexcept {
  Component* c = static_cast<Component*>(comp);
  if (!c) return fmi2Error;
  try {
    const std::string err = f(*c);
    if (err.empty()) return fmi2OK;
    log(c, fn, err.c_str());
  } catch (const std::exception& e) {
    log(c, fn, e.what());
  } catch (...) {
    log(c, fn, "unknown error");
  }
  return fmi2Error;
}

// "file:///a/b%20c" -> "/a/b c" (the only scheme FMI importers pass for a local FMU).
std::string path_of_uri(std::string uri) {
  if (uri.rfind("file://localhost/", 0) == 0) uri = uri.substr(16);
  else if (uri.rfind("file:///", 0) == 0) uri = uri.substr(7);
  else if (uri.rfind("file:/", 0) == 0) uri = uri.substr(5);
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size()) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  while (!out.empty() && out.back() == '/') out.pop_back();
  return out;
}

// stdio rather than fstream: iostreams would double the size of the statically linked library.
std::string read_config(const char* resources) {
  if (!resources || !*resources) throw std::invalid_argument("no fmuResourceLocation: the FMU's resources/clutchctl.cfg is needed");
  const std::string path = path_of_uri(resources) + "/clutchctl.cfg";
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw std::invalid_argument("cannot read " + path);
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f.get())) > 0;) text.append(buf, n);
  return text;
}

template <class T>
fmi2Status get_values(fmi2Component c, const char* fn, const fmi2ValueReference vr[], size_t n, T v[],
                      VarType t) noexcept {
  return guard(c, fn, [&](Component& x) -> std::string {
    for (size_t i = 0; i < n; ++i) {
      double d = 0.0;
      const std::string e = x.inst.get(vr[i], t, d);
      if (!e.empty()) return e;
      v[i] = static_cast<T>(d);
    }
    return {};
  });
}

template <class T>
fmi2Status set_values(fmi2Component c, const char* fn, const fmi2ValueReference vr[], size_t n, const T v[],
                      VarType t) noexcept {
  return guard(c, fn, [&](Component& x) -> std::string {
    for (size_t i = 0; i < n; ++i) {
      const std::string e = x.inst.set(vr[i], t, static_cast<double>(v[i]));
      if (!e.empty()) return e;
    }
    return {};
  });
}

fmi2Status unsupported(fmi2Component c, const char* fn) noexcept {
  return guard(c, fn, [](Component&) -> std::string { return "not supported by this FMU"; });
}

thread_local std::string g_describe;

}  // namespace

extern "C" {

// The variable table of the configuration text (resources/clutchctl.cfg), or "error\t<message>"
// for a configuration the FMU would refuse (parameters validated as at initialisation). The
// text stays valid until the next call from the same thread.
__attribute__((visibility("default"))) const char* clutchctl_fmu_describe(const char* config) noexcept {
  try {
    Instance inst(config ? config : "");
    Instance check = inst;
    check.enter_initialization();
    const std::string err = check.exit_initialization();
    g_describe = err.empty() ? inst.describe() : "error\t" + err;
  } catch (const std::exception& e) {
    try {
      g_describe = std::string("error\t") + e.what();
    } catch (...) {
      return "error\tout of memory";
    }
  } catch (...) {
    return "error\tunknown error";
  }
  return g_describe.c_str();
}

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

// The FMU logs errors only, always (above): nothing to switch.
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean, size_t, const fmi2String[]) {
  return c ? fmi2OK : fmi2Error;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions* cb, fmi2Boolean, fmi2Boolean) {
  const fmi2CallbackFunctions callbacks = cb ? *cb : fmi2CallbackFunctions{};
  const char* who = name ? name : "";
  const char* fn = "fmi2Instantiate";
  try {
    if (type != fmi2CoSimulation) {
      log(callbacks, who, fn, "this FMU is for co-simulation only");
      return nullptr;
    }
    Instance inst(read_config(resources));
    if (!guid || inst.guid != guid) {
      const std::string msg = "GUID '" + std::string(guid ? guid : "") + "' is not this FMU's ('" + inst.guid + "')";
      log(callbacks, who, fn, msg.c_str());
      return nullptr;
    }
    return new Component{std::move(inst), who, callbacks};
  } catch (const std::exception& e) {
    log(callbacks, who, fn, e.what());
  } catch (...) {
    log(callbacks, who, fn, "unknown error");
  }
  return nullptr;
}

void fmi2FreeInstance(fmi2Component c) { delete static_cast<Component*>(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real, fmi2Real start, fmi2Boolean, fmi2Real) {
  return guard(c, "fmi2SetupExperiment", [&](Component& x) { return x.inst.setup_experiment(start); });
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return guard(c, "fmi2EnterInitializationMode", [](Component& x) { return x.inst.enter_initialization(); });
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return guard(c, "fmi2ExitInitializationMode", [](Component& x) { return x.inst.exit_initialization(); });
}

fmi2Status fmi2Terminate(fmi2Component c) {
  return guard(c, "fmi2Terminate", [](Component& x) { return x.inst.terminate(); });
}

fmi2Status fmi2Reset(fmi2Component c) {
  return guard(c, "fmi2Reset", [](Component& x) -> std::string {
    x.inst.reset();
    return {};
  });
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
  return get_values(c, "fmi2GetReal", vr, n, v, VarType::Real);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
  return get_values(c, "fmi2GetInteger", vr, n, v, VarType::Integer);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
  return get_values(c, "fmi2GetBoolean", vr, n, v, VarType::Boolean);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], size_t n, fmi2String[]) {
  return n == 0 ? fmi2OK : unsupported(c, "fmi2GetString (the FMU has no String variables)");
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
  return set_values(c, "fmi2SetReal", vr, n, v, VarType::Real);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
  return set_values(c, "fmi2SetInteger", vr, n, v, VarType::Integer);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
  return set_values(c, "fmi2SetBoolean", vr, n, v, VarType::Boolean);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], size_t n, const fmi2String[]) {
  return n == 0 ? fmi2OK : unsupported(c, "fmi2SetString (the FMU has no String variables)");
}

// Not offered (canGetAndSetFMUstate, canSerializeFMUstate, providesDirectionalDerivative and
// canInterpolateInputs are false in the model description).
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) { return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) { return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) { return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, size_t*) {
  return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], size_t) {
  return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], size_t, fmi2FMUstate*) {
  return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], size_t,
                                        const fmi2ValueReference[], size_t, const fmi2Real[], fmi2Real[]) {
  return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2Integer[],
                                       const fmi2Real[]) {
  return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2Integer[],
                                        fmi2Real[]) {
  return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean) {
  // The step path: no allocation, no exception (do_step is noexcept and returns a literal).
  Component* c = static_cast<Component*>(comp);
  if (!c) return fmi2Error;
  const char* err = c->inst.do_step(t, h);
  if (!err) return fmi2OK;
  log(c, "fmi2DoStep", err);
  return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (fmi2DoStep never pends)"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind, fmi2Status*) {
  return unsupported(c, "fmi2GetStatus (fmi2DoStep never pends)");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real* v) {
  return guard(c, "fmi2GetRealStatus", [&](Component& x) -> std::string {
    if (k != fmi2LastSuccessfulTime) return "only fmi2LastSuccessfulTime is available";
    *v = x.inst.time();
    return {};
  });
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind, fmi2Integer*) {
  return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean* v) {
  return guard(c, "fmi2GetBooleanStatus", [&](Component&) -> std::string {
    if (k != fmi2Terminated) return "only fmi2Terminated is available";
    *v = fmi2False;  // the FMU never asks to stop
    return {};
  });
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind, fmi2String*) {
  return unsupported(c, "fmi2GetStringStatus");
}

}  // extern "C"
