// The FMI 2.0 C functions of cpp/fmu driven directly (as an importer does, without the zip):
// the closed loop of a controller and a plant instance, stepped controller first, is
// bit-identical to run_closed_loop and allocates nothing per period; misuse is fmi2Error with a
// logged reason, never an exception or a crash. Runs in the sanitizer tree too.
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "alloc_counter.hpp"
#include "benchmark_sequence.hpp"
#include "check.hpp"
#include "fmu/fmi2/fmi2Functions.h"
#include "fmu/instance.hpp"
#include "plant/truck.hpp"
#include "sim/closed_loop.hpp"

using clutchctl::fmu::Kind;

namespace {

std::string g_log;

void logger(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  g_log += buf;
  g_log += "\n";
}

const fmi2CallbackFunctions kCallbacks{logger, nullptr, nullptr, nullptr, nullptr};

fmi2ValueReference vr(Kind k, const char* name) {
  const auto& vars = clutchctl::fmu::variables(k);
  for (std::size_t i = 0; i < vars.size(); ++i)
    if (vars[i].name == name) return fmi2ValueReference(i);
  std::printf("no variable %s\n", name);
  std::abort();
}

// fmi2Instantiate with a resources folder holding clutchctl.cfg, as an FMU's unzipped
// resources/ (removed again: the instance reads it once).
fmi2Component instantiate(const std::string& cfg, const char* guid = "g", fmi2Type type = fmi2CoSimulation) {
  char tmpl[] = "/tmp/clutchctl-fmu-test-XXXXXX";
  const char* dir = mkdtemp(tmpl);
  CHECK(dir != nullptr);
  if (!dir) return nullptr;
  std::ofstream(std::string(dir) + "/clutchctl.cfg") << cfg;
  const std::string uri = std::string("file://") + dir;
  fmi2Component c = fmi2Instantiate("test", type, guid, uri.c_str(), &kCallbacks, fmi2False, fmi2False);
  std::filesystem::remove_all(dir);
  return c;
}

bool start(fmi2Component c) {
  return fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK &&
         fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK;
}

// The closed loop through the C functions against run_closed_loop, every logged sample.
void closed_loop(const std::string& ctl_cfg, const std::string& plant_cfg, const clutchctl::ControllerParams& cp,
                 const clutchctl::PlantParams& pp) {
  const std::vector<double> ref = bench::reference(1);
  const clutchctl::RunLog L = clutchctl::run_closed_loop(cp, pp, ref.data(), ref.size());
  fmi2Component ctl = instantiate("kind = controller\nguid = g\n" + ctl_cfg);
  fmi2Component plant = instantiate("kind = plant\nguid = g\n" + plant_cfg);
  CHECK(ctl && plant);
  if (!ctl || !plant) return;
  CHECK(start(ctl) && start(plant));
  const fmi2ValueReference meas[2] = {vr(Kind::Plant, "x1_meas"), vr(Kind::Plant, "p_meas")};
  const fmi2ValueReference state[3] = {vr(Kind::Plant, "x1"), vr(Kind::Plant, "x2"), vr(Kind::Plant, "p")};
  const fmi2ValueReference in[3] = {vr(Kind::Controller, "x1"), vr(Kind::Controller, "p"),
                                    vr(Kind::Controller, "x1_ref")};
  const fmi2ValueReference cmd_out[2] = {vr(Kind::Controller, "supply_cmd"), vr(Kind::Controller, "exhaust_cmd")};
  const fmi2ValueReference cmd_in[2] = {vr(Kind::Plant, "supply_cmd"), vr(Kind::Plant, "exhaust_cmd")};
  const fmi2ValueReference outs[3] = {vr(Kind::Controller, "V1"), vr(Kind::Controller, "x2_hat"),
                                      vr(Kind::Controller, "s")};
  int mismatches = 0;
  long allocations = 0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const double t = double(k) * 1e-3;
    fmi2Real y[2], x[3], u[3], o[3];
    fmi2Boolean c[2];
    const long before = alloc_counter::count();
    fmi2GetReal(plant, state, 3, x);
    fmi2GetReal(plant, meas, 2, y);
    u[0] = y[0];
    u[1] = y[1];
    u[2] = ref[k];
    fmi2SetReal(ctl, in, 3, u);
    const fmi2Status s1 = fmi2DoStep(ctl, t, 1e-3, fmi2True);
    fmi2GetBoolean(ctl, cmd_out, 2, c);
    fmi2GetReal(ctl, outs, 3, o);
    fmi2SetBoolean(plant, cmd_in, 2, c);
    const fmi2Status s2 = fmi2DoStep(plant, t, 1e-3, fmi2True);
    allocations += alloc_counter::count() - before;
    mismatches += s1 != fmi2OK || s2 != fmi2OK || x[0] != L.x1[k] || x[1] != L.x2[k] || x[2] != L.p[k] ||
                  y[0] != L.x1_meas[k] || y[1] != L.p_meas[k] || c[0] != L.supply_cmd[k] ||
                  c[1] != L.exhaust_cmd[k] || !(o[0] == L.V1[k] || (std::isnan(o[0]) && std::isnan(L.V1[k]))) ||
                  o[1] != L.x2_hat[k] || !(o[2] == L.s[k] || (std::isnan(o[2]) && std::isnan(L.s[k])));
  }
  CHECK(mismatches == 0);
  CHECK(allocations == 0);
  CHECK(fmi2Terminate(ctl) == fmi2OK && fmi2Terminate(plant) == fmi2OK);
  fmi2FreeInstance(ctl);
  fmi2FreeInstance(plant);
}

}  // namespace

TEST_CASE("controller III and the paper plant of valveset 1: bit-identical to run_closed_loop") {
  closed_loop("valveset = 1\ncontroller = 3\n", "valveset = 1\npreset = 0\n",
              clutchctl::valveset_controller(1, clutchctl::ControllerType::Combined), clutchctl::valveset_plant(1));
}

TEST_CASE("controller IV and the truck plant of valveset 2, with a parameter set") {
  clutchctl::ControllerParams cp = clutchctl::valveset_controller(2, clutchctl::ControllerType::Robust);
  cp.eps = 2e-6;
  closed_loop("valveset = 2\ncontroller = 4\neps = 2e-6\n", "valveset = 2\npreset = 2\n", cp,
              clutchctl::valveset_plant(2, clutchctl::PlantPreset::Truck));
}

TEST_CASE("misuse is fmi2Error with the reason logged") {
  g_log.clear();
  CHECK(instantiate("kind = controller\nguid = g\n", "other") == nullptr);
  CHECK(g_log.find("GUID 'other' is not this FMU's") != std::string::npos);
  CHECK(instantiate("kind = plant\nguid = g\nnosuch = 1\n") == nullptr);
  CHECK(g_log.find("'nosuch' is not a parameter") != std::string::npos);
  CHECK(instantiate("kind = plant\nguid = g\nmodel.Kl = x\n") == nullptr);
  CHECK(fmi2Instantiate("t", fmi2CoSimulation, "g", nullptr, &kCallbacks, fmi2False, fmi2False) == nullptr);
  CHECK(instantiate("kind = plant\nguid = g\n", "g", fmi2ModelExchange) == nullptr);

  fmi2Component c = instantiate("kind = plant\nguid = g\n");
  CHECK(c != nullptr);
  if (!c) return;
  const fmi2ValueReference kl = vr(Kind::Plant, "model.Kl"), x1 = vr(Kind::Plant, "x1");
  const fmi2Real bad = -1.0;
  fmi2Real v = 0.0;
  CHECK(fmi2SetReal(c, &x1, 1, &bad) == fmi2Error);  // an output
  CHECK(fmi2DoStep(c, 0.0, 1e-3, fmi2True) == fmi2Error);  // before initialisation
  CHECK(fmi2SetReal(c, &kl, 1, &bad) == fmi2OK);
  CHECK(fmi2EnterInitializationMode(c) == fmi2OK);
  g_log.clear();
  CHECK(fmi2ExitInitializationMode(c) == fmi2Error);
  CHECK(g_log.find("model.Kl must be in [0, 100000] N") != std::string::npos);
  CHECK(fmi2Reset(c) == fmi2OK);  // back to the configured start values
  CHECK(fmi2GetReal(c, &kl, 1, &v) == fmi2OK && v == clutchctl::valveset_plant(1).model.Kl);
  CHECK(start(c));
  CHECK(fmi2DoStep(c, 0.0, 1.5e-3, fmi2True) == fmi2Error);  // not whole periods
  CHECK(fmi2DoStep(c, 0.5, 1e-3, fmi2True) == fmi2Error);    // not the FMU's time
  CHECK(fmi2DoStep(c, 0.0, 3e-3, fmi2True) == fmi2OK);       // three periods
  CHECK(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &v) == fmi2OK && v == 3e-3);
  CHECK(fmi2SetReal(c, &kl, 1, &bad) == fmi2Error);  // fixed after initialisation
  CHECK(fmi2GetFMUstate(c, nullptr) == fmi2Error);
  fmi2FreeInstance(c);
  CHECK(fmi2DoStep(nullptr, 0.0, 1e-3, fmi2True) == fmi2Error);
}

TEST_MAIN()
