// One FMI 2.0 co-simulation instance of the controller tick or of the plant, in C++ terms:
// its variables (parameters from the visitors, inputs, outputs), the configuration the FMU's
// resources carry, and the FMI state machine. fmi2.cpp wraps it in the C functions; nothing
// here knows about C callbacks. Configure time (construction, parameters, initialisation)
// allocates and may throw; do_step does neither (the tick and the plant period are
// real-time safe).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "controller/controller.hpp"
#include "fmu/leaves.hpp"
#include "plant/plant.hpp"

namespace clutchctl::fmu {

enum class Kind : std::uint8_t { Controller, Plant };
enum class Causality : std::uint8_t { Parameter, Input, Output };
enum class Variability : std::uint8_t { Fixed, Continuous, Discrete };

struct Instance;

// One variable; its valueReference is its index in variables(kind).
struct Var {
  std::string name, unit, doc;
  VarType type = VarType::Real;
  Causality causality = Causality::Output;
  Variability variability = Variability::Discrete;
  double min = -field::kNoLimit, max = field::kNoLimit;
  bool nan_ok = false;
  // The model description lists it only for this controller type (0: always): the parameters
  // and outputs of IV, PID and SMC belong to their controller. Its valueReference stays.
  int only_type = 0;
  std::function<double(const Instance&)> get;
  std::function<void(Instance&, double)> set;  // empty for outputs
};

const std::vector<Var>& variables(Kind kind);

enum class Mode : std::uint8_t { Instantiated, Initialization, Step, Terminated };

struct Instance {
  // config: the FMU's resources/clutchctl.cfg, "name = value" lines ('#' comments): kind
  // (controller / plant), guid, then parameter start values by variable name (valveset,
  // controller / preset first, whatever their place). Throws std::invalid_argument naming the
  // bad line.
  explicit Instance(const std::string& config);

  // Each returns "" on success, else the message for the log (the C layer returns fmi2Error).
  std::string set(unsigned vr, VarType type, double value);
  std::string get(unsigned vr, VarType type, double& value) const;
  std::string setup_experiment(double start_time);
  std::string enter_initialization();
  std::string exit_initialization();
  // nullptr on success, else a static message: the step path allocates nothing.
  const char* do_step(double t, double h) noexcept;
  std::string terminate();
  void reset();  // back to the configured start values, Instantiated

  // The variable table with the start values of this configuration, one tab-separated line
  // per listed variable (clutchctl.fmu writes modelDescription.xml from it).
  std::string describe() const;
  double period() const;  // the tick / plant period of the current parameters [s]
  double time() const noexcept { return start_time + double(k) * period_; }

  Kind kind = Kind::Controller;
  std::string guid;
  Mode mode = Mode::Instantiated;
  double start_time = 0.0;
  std::int64_t k = 0;  // periods done
  double period_ = 1e-3;

  // Parameters: the preset of (valveset, type / preset) with the values set on top; an unset
  // leaf follows the preset, so changing valveset before initialisation changes it.
  int valveset = 1;
  int type = 3;    // controller: ControllerType 1..6; plant: PlantPreset 0..2
  bool full_state = false;
  std::vector<double> value;  // by leaf index
  std::vector<char> is_set;
  ControllerParams cpreset;
  PlantParams ppreset;
  void update_preset();
  double leaf_value(std::size_t i) const;

  // Controller: inputs, tick, last output.
  ControllerInput in;
  std::optional<Controller> ctl;
  ControllerOutput out;
  // Plant: inputs, plant, last sample.
  ValveCommand cmd;
  std::optional<Plant> plant;
  Measurement y{0.0, 0.0};

 private:
  std::string config_;  // for reset()
  void configure(const std::string& config);
};

}  // namespace clutchctl::fmu
