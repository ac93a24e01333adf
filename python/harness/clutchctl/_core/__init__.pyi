"""
clutchctl C++ core: actuator model, controllers I/II/III, plant, closed loop
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
from . import can
from . import node
__all__: list[str] = ['ActuatorModel', 'BacksteppingZ', 'ClosedLoop', 'Controller', 'ControllerOutput', 'ControllerParams', 'ControllerType', 'EXHAUST_VALVE_FLOW_LPS', 'FILTER_POLE', 'FlowModel', 'FrictionParams', 'Gains', 'Law', 'LoadEstimate', 'Measurement', 'MetricBands', 'OffReason', 'PidParams', 'Plant', 'PlantChange', 'PlantParams', 'PlantPreset', 'RobustMode', 'RobustParams', 'SmcParams', 'SupplyTankParams', 'V1', 'V2', 'VALVESET2_MIN_OPEN_INTERVAL', 'VALVE_FLOW_LPS', 'ValveBelief', 'ValveCommand', 'ValveTimingParams', 'a_of_z', 'backstepping_z', 'can', 'change_at', 'controller_type_names', 'derivative', 'load_range', 'loop_period', 'mass_flow_from_lps', 'mass_flow_rates', 'node', 'phi2_dot', 'plant_rates', 'rated_umax', 'run_closed_loop', 'run_open_loop', 'run_table_metrics', 's_of', 'table_metrics', 'to_string', 'tune_malloc', 'valve_flows', 'valveset_controller', 'valveset_model', 'valveset_plant']
class ActuatorModel:
    """
    Parameters of model (1), SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def V(self, x1: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        chamber volume [m^3] at x1 [m]
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def dfl(self, x1: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        d fl / d x1 [N/m]
        """
    def f(self, x1: typing.SupportsFloat | typing.SupportsIndex, x3: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        f(x1, x3) of eq (14) [m/s^2]
        """
    def fl(self, x1: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        clutch load [N] at x1 [m]
        """
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    def x3_star(self, x1_ref: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        equilibrium x3* [J], eq (2)
        """
    @property
    def A(self) -> float:
        """
        piston area [m^2], in [0.0001, 0.1] m^2
        """
    @A.setter
    def A(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def D(self) -> float:
        """
        viscous damping [N s/m], in [0, 1e+06] N s/m
        """
    @D.setter
    def D(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Kl(self) -> float:
        """
        load characteristic Kl of fl = Kl (1 - exp(-Ll x1)) - Ml x1 [N], in [0, 100000] N
        """
    @Kl.setter
    def Kl(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ll(self) -> float:
        """
        load characteristic Ll of fl [1/m], in [1, 100000] 1/m
        """
    @Ll.setter
    def Ll(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def M(self) -> float:
        """
        piston mass [kg], in [0.001, 1000] kg
        """
    @M.setter
    def M(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ml(self) -> float:
        """
        load characteristic Ml of fl [N/m], in [0, 1e+07] N/m
        """
    @Ml.setter
    def Ml(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def P0(self) -> float:
        """
        ambient pressure [Pa], in [1000, 1e+06] Pa
        """
    @P0.setter
    def P0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def PS(self) -> float:
        """
        supply pressure (above P0) [Pa], in (0, 1e+07] Pa
        """
    @PS.setter
    def PS(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def R(self) -> float:
        """
        gas constant of air [J/(kg K)], in [50, 5000] J/(kg K)
        """
    @R.setter
    def R(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def T0(self) -> float:
        """
        air temperature [K], in [150, 500] K
        """
    @T0.setter
    def T0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def V0(self) -> float:
        """
        chamber volume at x1 = 0 [m^3], in [1e-07, 0.1] m^3
        """
    @V0.setter
    def V0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_max(self) -> float:
        """
        upper dead stop (the lower one is at 0) [m], in [0.0001, 0.1] m
        """
    @x1_max.setter
    def x1_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Gains:
    """
    Tuning of controllers I and II (Appendix A).
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def alpha1(self) -> float:
        """
        V1 weight on z1^2, eq (4), in (0, 1e+07]
        """
    @alpha1.setter
    def alpha1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def alpha2(self) -> float:
        """
        V2 weight, eq (14) (beta2 = alpha2), in (0, 10000]
        """
    @alpha2.setter
    def alpha2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def b(self) -> float:
        """
        backstepping gain b [1/s], in [0, 1e+06] 1/s
        """
    @b.setter
    def b(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta1(self) -> float:
        """
        V1 weight on z2^2, eq (4), in (0, 10000]
        """
    @beta1.setter
    def beta1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k(self) -> float:
        """
        backstepping gain k [1/s], in (0, 1e+06] 1/s
        """
    @k.setter
    def k(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lambda1(self) -> float:
        """
        V1 weight on z3^2, eq (4), in (0, 10000]
        """
    @lambda1.setter
    def lambda1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lambda2(self) -> float:
        """
        V2 weight on x~3^2, eq (14), in (0, 10000]
        """
    @lambda2.setter
    def lambda2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ValveTimingParams:
    """
    Valve timing limits [s].
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def changeover(self) -> float:
        """
        both closed at least this long between supply and exhaust [s], in [0, 10] s
        """
    @changeover.setter
    def changeover(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_off(self) -> float:
        """
        a valve, once closed, stays closed at least this long [s], in [0, 10] s
        """
    @min_off.setter
    def min_off(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_on(self) -> float:
        """
        a valve, once opened, stays open at least this long [s], in [0, 10] s
        """
    @min_on.setter
    def min_on(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def min_open_interval(self) -> float:
        """
        a valve opens at most once per this [s], in [0, 10] s
        """
    @min_open_interval.setter
    def min_open_interval(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def shared_interval(self) -> bool:
        """
        the interval counts openings of both valves together
        """
    @shared_interval.setter
    def shared_interval(self, arg0: bool) -> None:
        ...
class ControllerType:
    """
    Members:
    
      LOCAL
    
      GLOBAL
    
      COMBINED
    
      ROBUST
    
      PID
    
      SMC
    """
    COMBINED: typing.ClassVar[ControllerType]
    GLOBAL: typing.ClassVar[ControllerType]
    LOCAL: typing.ClassVar[ControllerType]
    PID: typing.ClassVar[ControllerType]
    ROBUST: typing.ClassVar[ControllerType]
    SMC: typing.ClassVar[ControllerType]
    __members__: typing.ClassVar[dict[str, ControllerType]]
    @typing.overload
    def __eq__(self, other: ControllerType) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ControllerType) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class Law:
    """
    Members:
    
      OFF
    
      LOCAL
    
      GLOBAL
    """
    GLOBAL: typing.ClassVar[Law]
    LOCAL: typing.ClassVar[Law]
    OFF: typing.ClassVar[Law]
    __members__: typing.ClassVar[dict[str, Law]]
    @typing.overload
    def __eq__(self, other: Law) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: Law) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class OffReason:
    """
    Members:
    
      NONE
    
      DEAD_BAND
    
      NEAR_ZERO
    
      BAD_REFERENCE
    
      BAD_POSITION
    
      BAD_PRESSURE
    
      BAD_VELOCITY
    
      SETTLING
    
      HOLDING
    """
    BAD_POSITION: typing.ClassVar[OffReason]
    BAD_PRESSURE: typing.ClassVar[OffReason]
    BAD_REFERENCE: typing.ClassVar[OffReason]
    BAD_VELOCITY: typing.ClassVar[OffReason]
    DEAD_BAND: typing.ClassVar[OffReason]
    HOLDING: typing.ClassVar[OffReason]
    NEAR_ZERO: typing.ClassVar[OffReason]
    NONE: typing.ClassVar[OffReason]
    SETTLING: typing.ClassVar[OffReason]
    __members__: typing.ClassVar[dict[str, OffReason]]
    @typing.overload
    def __eq__(self, other: OffReason) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: OffReason) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class RobustMode:
    """
    Controller IV's mode
    
    Members:
    
      SETTLE
    
      MOVE
    
      PULSE
    
      HOLD
    
      RELEASE
    """
    HOLD: typing.ClassVar[RobustMode]
    MOVE: typing.ClassVar[RobustMode]
    PULSE: typing.ClassVar[RobustMode]
    RELEASE: typing.ClassVar[RobustMode]
    SETTLE: typing.ClassVar[RobustMode]
    __members__: typing.ClassVar[dict[str, RobustMode]]
    @typing.overload
    def __eq__(self, other: RobustMode) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: RobustMode) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class LoadEstimate:
    """
    Controller IV's load estimate and its confidence, SI units.
    """
    def __init__(self, Kl: typing.SupportsFloat | typing.SupportsIndex = 0.0, Ml: typing.SupportsFloat | typing.SupportsIndex = 0.0, Ll: typing.SupportsFloat | typing.SupportsIndex = 0.0, Fc: typing.SupportsFloat | typing.SupportsIndex = 0.0, p_std: typing.SupportsFloat | typing.SupportsIndex = 0.0, updates: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def Fc(self) -> float:
        """
        Coulomb friction [N]
        """
    @Fc.setter
    def Fc(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Kl(self) -> float:
        """
        [N]
        """
    @Kl.setter
    def Kl(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ll(self) -> float:
        """
        [1/m]
        """
    @Ll.setter
    def Ll(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ml(self) -> float:
        """
        [N/m]
        """
    @Ml.setter
    def Ml(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def p_std(self) -> float:
        """
        std of the equilibrium pressure at the reference [Pa]
        """
    @p_std.setter
    def p_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def updates(self) -> int:
        """
        rest points used
        """
    @updates.setter
    def updates(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ValveBelief:
    """
    Controller IV's valve model (a datasheet), SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def dead_time(self) -> float:
        """
        command to valve action, both valves [s], in [0, 0.1] s
        """
    @dead_time.setter
    def dead_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def exhaust_close_delay(self) -> float:
        """
        exhaust valve closing time [s], in [0, 0.1] s
        """
    @exhaust_close_delay.setter
    def exhaust_close_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def exhaust_open_delay(self) -> float:
        """
        exhaust valve opening time [s], in [0, 0.1] s
        """
    @exhaust_open_delay.setter
    def exhaust_open_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kappa(self) -> float:
        """
        ratio of specific heats, in (1, 2)
        """
    @kappa.setter
    def kappa(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def orifice(self) -> bool:
        """
        compressible orifice flow (else the ideal +-Umax)
        """
    @orifice.setter
    def orifice(self, arg0: bool) -> None:
        ...
    @property
    def supply_close_delay(self) -> float:
        """
        supply valve closing time [s], in [0, 0.1] s
        """
    @supply_close_delay.setter
    def supply_close_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def supply_open_delay(self) -> float:
        """
        supply valve opening time [s], in [0, 0.1] s
        """
    @supply_open_delay.setter
    def supply_open_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def umax_exhaust(self) -> float:
        """
        rated (choked) exhaust flow; 0: as the supply [kg/s], in [0, 1] kg/s
        """
    @umax_exhaust.setter
    def umax_exhaust(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def umax_supply(self) -> float:
        """
        rated (choked) supply flow; 0: the model's rated_umax [kg/s], in [0, 1] kg/s
        """
    @umax_supply.setter
    def umax_supply(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class RobustParams:
    """
    Controller IV configuration, SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def adapt_load(self) -> bool:
        """
        RLS estimate of the load (else the model's Kl, Ml, Ll)
        """
    @adapt_load.setter
    def adapt_load(self, arg0: bool) -> None:
        ...
    @property
    def adapt_valves(self) -> bool:
        """
        rated flows scaled by the air each fine pulse moved
        """
    @adapt_valves.setter
    def adapt_valves(self, arg0: bool) -> None:
        ...
    @property
    def coarse_tol(self) -> float:
        """
        the same outside the fine area [m], in (0, 0.1] m
        """
    @coarse_tol.setter
    def coarse_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dyn_every(self) -> int:
        """
        moving: one dynamic balance sample per this many periods [periods], in [1, 1000] periods
        """
    @dyn_every.setter
    def dyn_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def dyn_half(self) -> int:
        """
        moving: half width of the velocity fit [periods], in [2, 15] periods
        """
    @dyn_half.setter
    def dyn_half(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def dyn_noise(self) -> float:
        """
        moving: std of one dynamic balance sample in the path's correction [N], in (0, 100000] N
        """
    @dyn_noise.setter
    def dyn_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dyn_v_min(self) -> float:
        """
        moving: samples only above this speed (sliding friction) [m/s], in (0, 100] m/s
        """
    @dyn_v_min.setter
    def dyn_v_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fine(self) -> bool:
        """
        fine pulses from rest (else: move and settle only)
        """
    @fine.setter
    def fine(self, arg0: bool) -> None:
        ...
    @property
    def fine_max(self) -> float:
        """
        fine area, upper end [m], at least fine_min, at most 0.1 m
        """
    @fine_max.setter
    def fine_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fine_min(self) -> float:
        """
        fine area: targets in [fine_min, fine_max] [m], in [0, 0.1] m
        """
    @fine_min.setter
    def fine_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fine_tol(self) -> float:
        """
        fine pulses while |x1 - x1_ref| exceeds this, in the fine area [m], in (0, 0.1] m
        """
    @fine_tol.setter
    def fine_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_noise(self) -> float:
        """
        RLS: std of the static force balance at rest [N], in (0, 100000] N
        """
    @force_noise.setter
    def force_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def forgetting(self) -> float:
        """
        rest estimator: the RLS's forgetting factor per rest; the stack's: the share of its weight a rest keeps per later rest, in (0.5, 1]
        """
    @forgetting.setter
    def forgetting(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction(self) -> bool:
        """
        Coulomb friction in the estimate and the air targets
        """
    @friction.setter
    def friction(self, arg0: bool) -> None:
        ...
    @property
    def friction_init(self) -> float:
        """
        Coulomb friction the estimate starts from (a calibration's; 0: none known) [N], in [0, 100000] N
        """
    @friction_init.setter
    def friction_init(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_max(self) -> float:
        """
        projection bound of the Coulomb friction estimate [N], in [0, 100000] N
        """
    @friction_max.setter
    def friction_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_prior(self) -> float:
        """
        prior std of the Coulomb friction estimate [N], in [0, 100000] N
        """
    @friction_prior.setter
    def friction_prior(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def hold_grace(self) -> float:
        """
        hold: hold_wake applies once Hold has lasted this long (before, Hold re-plans from every still window) [s], in [0, 1] s
        """
    @hold_grace.setter
    def hold_grace(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def hold_wake(self) -> float:
        """
        hold: re-plans only once the rest moved more than this from the one Hold was decided at; 0: from every still window [m], in [0, 0.1] m
        """
    @hold_wake.setter
    def hold_wake(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def land_max(self) -> float:
        """
        sticking piston: largest aim short of (or past) the target [m], at most land_min
        """
    @land_max.setter
    def land_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def land_min(self) -> float:
        """
        sticking piston: moves longer than this learn and use the aim [m], in [0, 0.1] m
        """
    @land_min.setter
    def land_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def land_rate(self) -> float:
        """
        sticking piston: share of a move's overshoot its direction's aim learns per move; 0: off, in [0, 1]
        """
    @land_rate.setter
    def land_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def learn_moving(self) -> bool:
        """
        air targets corrected by the dynamic balance while the piston slides
        """
    @learn_moving.setter
    def learn_moving(self, arg0: bool) -> None:
        ...
    @property
    def max_fine_pulses(self) -> int:
        """
        then only pulses that halve the error: no hunting, in [0, 1000]
        """
    @max_fine_pulses.setter
    def max_fine_pulses(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_pulse(self) -> int:
        """
        longest fine pulse [periods], in [1, 1000] periods
        """
    @max_pulse.setter
    def max_pulse(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def pair_gain(self) -> float:
        """
        fine: no pair within the tolerance: the nearest if its residual is below this share of the error; 0: off, in [0, 1]
        """
    @pair_gain.setter
    def pair_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pair_reach(self) -> float:
        """
        fine: the first pulse of a pair goes at most this far past the target [m], in (0, 0.1] m
        """
    @pair_reach.setter
    def pair_reach(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def predict_delays(self) -> bool:
        """
        close early by the air the valve still passes (else: at target)
        """
    @predict_delays.setter
    def predict_delays(self, arg0: bool) -> None:
        ...
    @property
    def prior_weight(self) -> float:
        """
        stack (rest_stack): weight of the prior against the rests, eq (IV.10), in (0, 1000]
        """
    @prior_weight.setter
    def prior_weight(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rest_band_p(self) -> float:
        """
        rest: spread in pressure below this [Pa], in (0, 1e+06] Pa
        """
    @rest_band_p.setter
    def rest_band_p(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rest_band_x(self) -> float:
        """
        rest: spread in position below this [m], in (0, 0.1] m
        """
    @rest_band_x.setter
    def rest_band_x(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rest_curve(self) -> float:
        """
        rest: ends minus middle of the window below this (no turning point); 0: off [m], in [0, 0.1] m
        """
    @rest_curve.setter
    def rest_curve(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rest_quiet(self) -> float:
        """
        rest: no valve action for this long [s], in [0, 1] s
        """
    @rest_quiet.setter
    def rest_quiet(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rest_stack(self) -> int:
        """
        rest estimator: 0 RLS with forgetting, eq (IV.4); n >= 4: the best fit of a stack of n rests and the prior, eq (IV.10), in [0, 32]
        """
    @rest_stack.setter
    def rest_stack(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def rest_window(self) -> int:
        """
        rest: the last n samples [periods], in [2, 32] periods
        """
    @rest_window.setter
    def rest_window(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sec_reach(self) -> float:
        """
        fine: the last pulse's measured air per position sizes the next within this distance [m], in [0, 0.1] m
        """
    @sec_reach.setter
    def sec_reach(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stick_seen(self) -> bool:
        """
        a reversal crosses the friction band only once a pulse was seen to stick
        """
    @stick_seen.setter
    def stick_seen(self, arg0: bool) -> None:
        ...
    @property
    def stuck_noise(self) -> float:
        """
        RLS: the same at a rest after a pulse that did not move the piston [N], in (0, 100000] N
        """
    @stuck_noise.setter
    def stuck_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def valve_gain_max(self) -> float:
        """
        rated-flow correction, upper bound, in [1, 100]
        """
    @valve_gain_max.setter
    def valve_gain_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def valve_gain_min(self) -> float:
        """
        rated-flow correction, lower bound, in (0, 1]
        """
    @valve_gain_min.setter
    def valve_gain_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def valve_gain_rate(self) -> float:
        """
        step of the rated-flow correction per pulse, in [0, 10]
        """
    @valve_gain_rate.setter
    def valve_gain_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def valves(self) -> ValveBelief:
        """
        the datasheet's valves
        """
    @valves.setter
    def valves(self, arg0: ValveBelief) -> None:
        ...
class PidParams:
    """
    Baseline PWM-PID configuration, SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def duty_gain(self) -> float:
        """
        duty (fraction of a frame) per pressure error [1/Pa], in (0, 0.01] 1/Pa
        """
    @duty_gain.setter
    def duty_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def frame(self) -> int:
        """
        PWM frame [periods], in [1, 100] periods
        """
    @frame.setter
    def frame(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def i_max(self) -> float:
        """
        clamp of the integral term [Pa], in [0, 1e+07] Pa
        """
    @i_max.setter
    def i_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kd(self) -> float:
        """
        pressure demand per velocity, on the filtered velocity [Pa s/m], in [0, 1e+10] Pa s/m
        """
    @kd.setter
    def kd(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ki(self) -> float:
        """
        pressure demand per integrated position error [Pa/(m s)], in [0, 1e+13] Pa/(m s)
        """
    @ki.setter
    def ki(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp(self) -> float:
        """
        pressure demand per position error [Pa/m], in [0, 1e+11] Pa/m
        """
    @kp.setter
    def kp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def p_dead(self) -> float:
        """
        no pulse while |p_ref - p| is below this [Pa], in [0, 1e+07] Pa
        """
    @p_dead.setter
    def p_dead(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class SmcParams:
    """
    Baseline sliding-mode configuration, SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def kpress(self) -> float:
        """
        surface: weight of p - p_eq(x1_ref) [m/(s Pa)], in [0, 0.1] m/(s Pa)
        """
    @kpress.setter
    def kpress(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lam(self) -> float:
        """
        surface: weight of the position error [1/s], in (0, 1e+06] 1/s
        """
    @lam.setter
    def lam(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def phi(self) -> float:
        """
        boundary layer: valves closed while |s| <= phi [m/s], in [0, 100] m/s
        """
    @phi.setter
    def phi(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def phi_off(self) -> float:
        """
        an open valve closes once |s| < phi_off (<= phi) [m/s], in [0, phi]
        """
    @phi_off.setter
    def phi_off(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FlowModel:
    """
    Members:
    
      IDEAL
    
      ORIFICE
    """
    IDEAL: typing.ClassVar[FlowModel]
    ORIFICE: typing.ClassVar[FlowModel]
    __members__: typing.ClassVar[dict[str, FlowModel]]
    @typing.overload
    def __eq__(self, other: FlowModel) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FlowModel) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class ControllerParams:
    """
    Controller configuration, SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def dead_band(self) -> float:
        """
        valves closed while |x1 - x1*| is below [m], in [0, 0.005] m
        """
    @dead_band.setter
    def dead_band(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def eps(self) -> float:
        """
        controller III: the local law inside V1 <= eps [J^2], in [0, 1000] J^2
        """
    @eps.setter
    def eps(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def filter_pole(self) -> float:
        """
        velocity filter double pole (below pi / period) [rad/s], in (0, 1e+07] rad/s
        """
    @filter_pole.setter
    def filter_pole(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gains(self) -> Gains:
        """
        tuning of the laws I and II
        """
    @gains.setter
    def gains(self, arg0: Gains) -> None:
        ...
    @property
    def model(self) -> ActuatorModel:
        """
        the controller's model of the plant (may differ from it)
        """
    @model.setter
    def model(self, arg0: ActuatorModel) -> None:
        ...
    @property
    def near_zero(self) -> float:
        """
        no exhaust while x1 is below (the rest stop) [m], in [0, 0.005] m
        """
    @near_zero.setter
    def near_zero(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def p_meas_max(self) -> float:
        """
        plausible absolute pressure, high [Pa], in (0, 1e+07] Pa
        """
    @p_meas_max.setter
    def p_meas_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def p_meas_min(self) -> float:
        """
        plausible absolute pressure, low (below p_meas_max) [Pa], in [0, 1e+07] Pa
        """
    @p_meas_min.setter
    def p_meas_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        """
        tick period [s], in [1e-06, 1] s
        """
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pid(self) -> PidParams:
        """
        baseline PID only
        """
    @pid.setter
    def pid(self, arg0: PidParams) -> None:
        ...
    @property
    def robust(self) -> RobustParams:
        """
        controller IV only
        """
    @robust.setter
    def robust(self, arg0: RobustParams) -> None:
        ...
    @property
    def smc(self) -> SmcParams:
        """
        baseline SMC only
        """
    @smc.setter
    def smc(self, arg0: SmcParams) -> None:
        ...
    @property
    def timing(self) -> ValveTimingParams:
        """
        valve opening limits
        """
    @timing.setter
    def timing(self, arg0: ValveTimingParams) -> None:
        ...
    @property
    def type(self) -> ControllerType:
        """
        the controller: I (local), II (global), III (dual mode), IV (robust) or a baseline, local (I), global (II), combined (III), robust (IV), pid or smc
        """
    @type.setter
    def type(self, arg0: ControllerType) -> None:
        ...
    @property
    def x1_meas_max(self) -> float:
        """
        plausible position, high [m], in [-0.1, 0.1] m
        """
    @x1_meas_max.setter
    def x1_meas_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_meas_min(self) -> float:
        """
        plausible position, low (below x1_meas_max, V(x1) >= 0.1 V0) [m], in [-0.1, 0.1] m
        """
    @x1_meas_min.setter
    def x1_meas_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x2_meas_max(self) -> float:
        """
        plausible |velocity|, when measured [m/s], in [0, 100] m/s
        """
    @x2_meas_max.setter
    def x2_meas_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PlantParams:
    """
    Simulated actuator configuration, SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def dead_time(self) -> float:
        """
        pure dead time before the valve delays [s], in [0, 0.1] s
        """
    @dead_time.setter
    def dead_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def exhaust_close_delay(self) -> float:
        """
        exhaust valve closing time [s], in [0, 0.1] s
        """
    @exhaust_close_delay.setter
    def exhaust_close_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def exhaust_open_delay(self) -> float:
        """
        exhaust valve opening time [s], in [0, 0.1] s
        """
    @exhaust_open_delay.setter
    def exhaust_open_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def flow(self) -> FlowModel:
        """
        valve flow model: ideal (+-Umax) or orifice, ideal or orifice
        """
    @flow.setter
    def flow(self, arg0: FlowModel) -> None:
        ...
    @property
    def friction(self) -> ...:
        """
        piston friction of the truck plant (off by default)
        """
    @friction.setter
    def friction(self, arg0: ...) -> None:
        ...
    @property
    def kappa(self) -> float:
        """
        ratio of specific heats (orifice flow), in (1, 2)
        """
    @kappa.setter
    def kappa(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def model(self) -> ActuatorModel:
        """
        the simulated actuator
        """
    @model.setter
    def model(self, arg0: ActuatorModel) -> None:
        ...
    @property
    def p_init(self) -> float:
        """
        initial absolute chamber pressure (NaN: ambient P0) [Pa], in (0, 1e+07] Pa (or NaN for ambient)
        """
    @p_init.setter
    def p_init(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def p_noise(self) -> float:
        """
        pressure noise, standard deviation [Pa], in [0, 1e+07] Pa
        """
    @p_noise.setter
    def p_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def p_quant(self) -> float:
        """
        pressure quantisation step [Pa], in [0, 1e+07] Pa
        """
    @p_quant.setter
    def p_quant(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        """
        controller period [s], in [1e-06, 1] s
        """
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        """
        noise generator seed, a whole number in [0, 2^64 - 1]
        """
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def substeps(self) -> int:
        """
        RK4 steps per period, in [1, 10000]
        """
    @substeps.setter
    def substeps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def supply_close_delay(self) -> float:
        """
        supply valve closing time [s], in [0, 0.1] s
        """
    @supply_close_delay.setter
    def supply_close_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def supply_open_delay(self) -> float:
        """
        supply valve opening time [s], in [0, 0.1] s
        """
    @supply_open_delay.setter
    def supply_open_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def supply_tank(self) -> ...:
        """
        supply tank of the truck plant (off by default)
        """
    @supply_tank.setter
    def supply_tank(self, arg0: ...) -> None:
        ...
    @property
    def umax_exhaust(self) -> float:
        """
        exhaust valve's rated flow (orifice: the choked flow from PS) [kg/s], in [1e-06, 1] kg/s
        """
    @umax_exhaust.setter
    def umax_exhaust(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def umax_supply(self) -> float:
        """
        supply valve's rated flow (orifice: the choked flow from PS) [kg/s], in [1e-06, 1] kg/s
        """
    @umax_supply.setter
    def umax_supply(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_init(self) -> float:
        """
        initial position, at rest [m], in [0, model.x1_max]
        """
    @x1_init.setter
    def x1_init(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_noise(self) -> float:
        """
        position noise, standard deviation [m], in [0, 0.1] m
        """
    @x1_noise.setter
    def x1_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_quant(self) -> float:
        """
        position quantisation step [m], in [0, 0.1] m
        """
    @x1_quant.setter
    def x1_quant(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x2_init(self) -> float:
        """
        initial velocity [m/s], in [-100, 100] m/s
        """
    @x2_init.setter
    def x2_init(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class BacksteppingZ:
    @property
    def G(self) -> float:
        ...
    @property
    def phi2(self) -> float:
        ...
    @property
    def z1(self) -> float:
        ...
    @property
    def z2(self) -> float:
        ...
    @property
    def z3(self) -> float:
        ...
class ValveCommand:
    exhaust: bool
    supply: bool
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, supply: bool, exhaust: bool) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def w(self) -> int:
        """
        +1 supply, 0 closed, -1 exhaust
        """
class ControllerOutput:
    def __repr__(self) -> str:
        ...
    @property
    def Fc_hat(self) -> float:
        """
        IV's Coulomb friction estimate [N]
        """
    @property
    def Kl_hat(self) -> float:
        """
        IV's load estimate [N]
        """
    @property
    def Ll_hat(self) -> float:
        """
        [1/m]
        """
    @property
    def Ml_hat(self) -> float:
        """
        [N/m]
        """
    @property
    def V1(self) -> float:
        ...
    @property
    def V2(self) -> float:
        ...
    @property
    def cmd(self) -> ValveCommand:
        ...
    @property
    def law(self) -> Law:
        ...
    @property
    def load_updates(self) -> int:
        ...
    @property
    def mode(self) -> RobustMode:
        """
        controller IV's mode
        """
    @property
    def p_eq_std(self) -> float:
        """
        std of the equilibrium pressure at the reference [Pa]
        """
    @property
    def reason(self) -> OffReason:
        ...
    @property
    def s(self) -> float:
        ...
    @property
    def timing_limited(self) -> bool:
        ...
    @property
    def valve_gain_exhaust(self) -> float:
        ...
    @property
    def valve_gain_supply(self) -> float:
        ...
    @property
    def w_law(self) -> int:
        ...
    @property
    def x2_hat(self) -> float:
        """
        [m/s]
        """
    @property
    def x3(self) -> float:
        """
        [J]
        """
    @property
    def x3_err(self) -> float:
        """
        [J]
        """
    @property
    def z1(self) -> float:
        ...
    @property
    def z2(self) -> float:
        ...
    @property
    def z3(self) -> float:
        ...
class Controller:
    def __init__(self, params: ControllerParams) -> None:
        ...
    def load_estimate(self, x1_ref: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> LoadEstimate:
        """
        controller IV's load estimate (p_std at x1_ref [m])
        """
    def reset(self) -> None:
        ...
    def set_load_estimate(self, estimate: LoadEstimate) -> None:
        """
        start controller IV from a saved estimate: clamped into load_range, covariance kept
        """
    def step(self, x1: typing.SupportsFloat | typing.SupportsIndex, p: typing.SupportsFloat | typing.SupportsIndex, x1_ref: typing.SupportsFloat | typing.SupportsIndex, x2: typing.Any = None) -> ControllerOutput:
        """
        One 1 ms tick from measured x1 [m], p [Pa abs], reference [m], optional x2 [m/s].
        """
    def step_w(self, x1: typing.SupportsFloat | typing.SupportsIndex, p: typing.SupportsFloat | typing.SupportsIndex, x1_ref: typing.SupportsFloat | typing.SupportsIndex) -> int:
        """
        step without x2, returning only w: +1 supply, 0 closed, -1 exhaust (the same tick as step; the full ControllerOutput stays with step)
        """
    @property
    def params(self) -> ControllerParams:
        ...
class Measurement:
    def __repr__(self) -> str:
        ...
    @property
    def p(self) -> float:
        """
        [Pa]
        """
    @property
    def x1(self) -> float:
        """
        [m]
        """
class PlantChange:
    """
    The plant's parameters at one time of a change schedule, relative to its own: factors on Kl, Ml, Ll, on both valves' rated flows and on both closing delays, and a ceiling on the supply pressure [Pa abs] (inf: none). Defaults: no change.
    """
    def __init__(self, *, Kl: typing.SupportsFloat | typing.SupportsIndex = 1.0, Ml: typing.SupportsFloat | typing.SupportsIndex = 1.0, Ll: typing.SupportsFloat | typing.SupportsIndex = 1.0, supply_capacity: typing.SupportsFloat | typing.SupportsIndex = 1.0, exhaust_capacity: typing.SupportsFloat | typing.SupportsIndex = 1.0, close_delay: typing.SupportsFloat | typing.SupportsIndex = 1.0, supply_max: typing.SupportsFloat | typing.SupportsIndex = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def Kl(self) -> float:
        """
        factor on the load's Kl
        """
    @Kl.setter
    def Kl(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ll(self) -> float:
        """
        factor on the load's Ll
        """
    @Ll.setter
    def Ll(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ml(self) -> float:
        """
        factor on the load's Ml
        """
    @Ml.setter
    def Ml(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def close_delay(self) -> float:
        """
        factor on both valves' closing delays
        """
    @close_delay.setter
    def close_delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def exhaust_capacity(self) -> float:
        """
        factor on the exhaust valve's rated flow
        """
    @exhaust_capacity.setter
    def exhaust_capacity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def supply_capacity(self) -> float:
        """
        factor on the supply valve's rated flow
        """
    @supply_capacity.setter
    def supply_capacity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def supply_max(self) -> float:
        """
        ceiling on the supply pressure [Pa abs] (inf: none)
        """
    @supply_max.setter
    def supply_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Plant:
    def __init__(self, params: PlantParams) -> None:
        ...
    def measure(self) -> Measurement:
        ...
    def measure_xp(self) -> tuple[float, float]:
        """
        measure as a tuple (x1 [m], p [Pa abs]), no Measurement object
        """
    def reset(self) -> None:
        ...
    def set_changes(self, changes: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, PlantChange]]) -> None:
        """
        a plant that changes while it runs: [(t [s], PlantChange), ...] in increasing time, linear between knots, applied at the start of every period (plant/change_schedule.hpp); [] for none
        """
    def set_state(self, x1: typing.SupportsFloat | typing.SupportsIndex, x2: typing.SupportsFloat | typing.SupportsIndex, x3: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        state now: x1 [m], x2 [m/s], x3 = p V [J]
        """
    def step(self, cmd: ValveCommand) -> None:
        ...
    def step_w(self, w: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        step holding w: +1 supply, 0 closed, -1 exhaust
        """
    @property
    def air_compressor(self) -> float:
        """
        air delivered by the compressor so far [kg]
        """
    @property
    def air_in(self) -> float:
        ...
    @property
    def air_out(self) -> float:
        ...
    @property
    def change(self) -> PlantChange:
        """
        the PlantChange in force now
        """
    @property
    def compressor_on(self) -> bool:
        """
        compressor loaded
        """
    @property
    def exhaust_open(self) -> bool:
        ...
    @property
    def params(self) -> PlantParams:
        ...
    @property
    def pressure(self) -> float:
        ...
    @property
    def state(self) -> tuple[float, float, float]:
        ...
    @property
    def stuck(self) -> bool:
        """
        friction holds the piston at rest
        """
    @property
    def supply_open(self) -> bool:
        ...
    @property
    def supply_pressure(self) -> float:
        """
        supply pressure [Pa abs]: the tank's, else model.PS
        """
    @property
    def time(self) -> float:
        ...
class ClosedLoop:
    """
    The closed loop kept alive between run() calls, for long runs in chunks.
    """
    def __init__(self, controller: ControllerParams, plant: PlantParams, full_state: bool = False, signals: collections.abc.Sequence[str] | None = None, every: typing.SupportsInt | typing.SupportsIndex = 1, changes: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, PlantChange]] = []) -> None:
        ...
    def run(self, reference: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> dict:
        """
        the next len(reference) periods from where the last call stopped; a dict of numpy arrays
        """
    @property
    def ticks(self) -> int:
        """
        periods run so far
        """
class MetricBands:
    """
    The definitions the batch table's metrics use, SI (clutchctl.metrics holds the values).
    """
    def __init__(self) -> None:
        ...
    @property
    def coarse(self) -> float:
        """
        [m] the t_04 band
        """
    @coarse.setter
    def coarse(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def end_window(self) -> float:
        """
        [s] window of the steady-state error
        """
    @end_window.setter
    def end_window(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def engage_hi(self) -> float:
        """
        [m] engage area, upper end (inclusive)
        """
    @engage_hi.setter
    def engage_hi(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def engage_lo(self) -> float:
        """
        [m] engage area, lower end (inclusive)
        """
    @engage_lo.setter
    def engage_lo(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fine(self) -> float:
        """
        [m] the t_02 band
        """
    @fine.setter
    def fine(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        """
        [s] sample period
        """
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reach_time(self) -> float:
        """
        [s] requirement: reach time after the ramp
        """
    @reach_time.setter
    def reach_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def steady_error(self) -> float:
        """
        [m] requirement: steady-state error below
        """
    @steady_error.setter
    def steady_error(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FrictionParams:
    """
    Piston friction (truck plant): Coulomb, static with Stribeck fall-off, viscous; exact stick/slip. SI units.
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def Fc(self) -> float:
        """
        Coulomb (sliding) friction [N], in [0, 100000] N
        """
    @Fc.setter
    def Fc(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Fs(self) -> float:
        """
        static friction: the largest force held at rest, breakaway [N], >= friction.Fc, at most 1e+05 N
        """
    @Fs.setter
    def Fs(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Fv(self) -> float:
        """
        viscous friction on top of model.D [N s/m], in [0, 1e+06] N s/m
        """
    @Fv.setter
    def Fv(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def enabled(self) -> bool:
        """
        friction on (off: the paper's frictionless piston)
        """
    @enabled.setter
    def enabled(self, arg0: bool) -> None:
        ...
    @property
    def v_stick(self) -> float:
        """
        Karnopp band: a decelerating piston slower than this sticks if the force test lets it [m/s], in [0, friction.vs)
        """
    @v_stick.setter
    def v_stick(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def vs(self) -> float:
        """
        Stribeck velocity: friction falls from Fs to Fc over ~vs [m/s], in [1e-06, 100] m/s
        """
    @vs.setter
    def vs(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class SupplyTankParams:
    """
    Supply tank with a governed compressor (truck plant); pressures absolute [Pa].
    """
    @staticmethod
    def fields() -> list:
        """
        Every field once, in declaration order: name, unit, doc, kind ('float', 'int', 'bool', 'enum', 'struct'), type (the class of an enum or struct field), min, max, min_inclusive, max_inclusive, nan_ok, ablation (a switch of an ablation), limits (the rule validate() applies, in words), key (clutchd's configuration key of a node field, else None), key_scale and key_unit (the key's unit).
        """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def validate(self, P0: typing.SupportsFloat | typing.SupportsIndex) -> str:
        """
        '' if valid, else a message naming the first bad field
        """
    @property
    def V(self) -> float:
        """
        tank volume [m^3], in [1e-05, 10] m^3
        """
    @V.setter
    def V(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def cut_in(self) -> float:
        """
        the governor loads the compressor at or below this, absolute [Pa], above model.P0, at most 1e+07 Pa
        """
    @cut_in.setter
    def cut_in(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def cut_out(self) -> float:
        """
        the governor unloads the compressor at or above this, absolute [Pa], above supply_tank.cut_in, at most 1e+07 Pa
        """
    @cut_out.setter
    def cut_out(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def enabled(self) -> bool:
        """
        tank on (off: the supply is model.PS)
        """
    @enabled.setter
    def enabled(self, arg0: bool) -> None:
        ...
    @property
    def p_init(self) -> float:
        """
        tank pressure at reset, absolute [Pa], above model.P0, at most 1e+07 Pa
        """
    @p_init.setter
    def p_init(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def w_compressor(self) -> float:
        """
        compressor delivery when loaded [kg/s], in [0, 1] kg/s
        """
    @w_compressor.setter
    def w_compressor(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PlantPreset:
    """
    Members:
    
      PAPER
    
      REALISTIC
    
      TRUCK
    """
    PAPER: typing.ClassVar[PlantPreset]
    REALISTIC: typing.ClassVar[PlantPreset]
    TRUCK: typing.ClassVar[PlantPreset]
    __members__: typing.ClassVar[dict[str, PlantPreset]]
    @typing.overload
    def __eq__(self, other: PlantPreset) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PlantPreset) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
@typing.overload
def V1(gains: Gains, z: BacksteppingZ) -> float:
    """
    eq (4)
    """
@typing.overload
def V1(gains: Gains, z: typing.Annotated[numpy.typing.ArrayLike, BacksteppingZ]) -> typing.Any:
    """
    eq (4)
    """
def V2(model: ActuatorModel, gains: Gains, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x3: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x1_ref: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    eq (14)
    """
@typing.overload
def a_of_z(model: ActuatorModel, gains: Gains, x1: typing.SupportsFloat | typing.SupportsIndex, z: BacksteppingZ) -> float:
    """
    eq (10)
    """
@typing.overload
def a_of_z(model: ActuatorModel, gains: Gains, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], z: typing.Annotated[numpy.typing.ArrayLike, BacksteppingZ]) -> typing.Any:
    """
    eq (10)
    """
def backstepping_z(model: ActuatorModel, gains: Gains, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x3: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x1_ref: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    eqs (23), (27), (35)
    """
def change_at(changes: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, PlantChange]], t: typing.SupportsFloat | typing.SupportsIndex) -> PlantChange:
    """
    the PlantChange of a change schedule at time t [s]
    """
def controller_type_names() -> list:
    """
    (paper numeral, word, ControllerType) of every controller: the names clutchd, the C API and clutchctl.params accept
    """
def derivative(model: ActuatorModel, x1: typing.SupportsFloat | typing.SupportsIndex, x2: typing.SupportsFloat | typing.SupportsIndex, x3: typing.SupportsFloat | typing.SupportsIndex, mdot: typing.SupportsFloat | typing.SupportsIndex) -> tuple[float, float, float]:
    """
    model (1): (x1', x2', x3') for net mass flow mdot [kg/s] into the chamber
    """
def load_range(model: ActuatorModel, robust: RobustParams) -> tuple[LoadEstimate, LoadEstimate]:
    """
    (lo, hi): the LoadEstimate ranges controller IV projects its estimate onto
    """
def loop_period(controller: Controller, plant: Plant, x1_ref: typing.SupportsFloat | typing.SupportsIndex) -> int:
    """
    one period in one call: measure, controller tick, plant period; returns w
    """
def mass_flow_from_lps(q_lps: typing.SupportsFloat | typing.SupportsIndex, R: typing.SupportsFloat | typing.SupportsIndex = 288.0, T0: typing.SupportsFloat | typing.SupportsIndex = 293.0) -> float:
    """
    mass flow [kg/s] of a standard volumetric flow [l/s]
    """
def mass_flow_rates(model: ActuatorModel, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x3: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], mdot: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (3, n) array of (x1', x2', x3') for net mass flows mdot [kg/s] into the chamber: model (1)
    """
@typing.overload
def phi2_dot(model: ActuatorModel, gains: Gains, x1: typing.SupportsFloat | typing.SupportsIndex, z: BacksteppingZ) -> float:
    """
    d phi2 / dt along model (1), eq (36)
    """
@typing.overload
def phi2_dot(model: ActuatorModel, gains: Gains, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], z: typing.Annotated[numpy.typing.ArrayLike, BacksteppingZ]) -> typing.Any:
    """
    d phi2 / dt along model (1), eq (36)
    """
def plant_rates(plant: Plant, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x3: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], u1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], u2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (3, n) array of (x1', x2', x3') [m/s, m/s^2, W] at states x1 [m], x2 [m/s], x3 [J] with supply / exhaust openings u1, u2 (1 open, 0 closed): model (1) with the plant's valve flow
    """
def rated_umax(model: ActuatorModel) -> float:
    """
    the paper's Umax [kg/s]: the valves' rated VALVE_FLOW_LPS as mass flow of the model's air
    """
def run_closed_loop(controller: ControllerParams, plant: PlantParams, reference: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], full_state: bool = False, signals: collections.abc.Sequence[str] | None = None, every: typing.SupportsInt | typing.SupportsIndex = 1, changes: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, PlantChange]] = []) -> dict:
    """
    Whole closed-loop run in C++; returns a dict of numpy arrays, one entry per 1 ms (per `every` periods), only the named `signals` if given. The arrays own the C++ buffers. changes: a plant that changes during the run, [(t [s], PlantChange), ...] (Plant.set_changes).
    """
def run_open_loop(plant: PlantParams, cmd: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], begin: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], end: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    Recorded valve commands replayed open loop through the plant, segment by segment (sim/open_loop.hpp): cmd per tick (bit 0 supply, bit 1 exhaust); each segment [begin, end) starts at rest at x1 [m] and absolute pressure p [Pa], valves closed. Returns (x1, p) arrays [m], [Pa] of len(cmd), NaN outside the segments.
    """
def run_table_metrics(controller: ControllerParams, plant: PlantParams, reference: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], full_state: bool, bands: MetricBands, changes: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, PlantChange]] = []) -> dict:
    """
    A closed-loop run logging only what the batch metrics read, and its metrics (table_metrics); a dict.
    """
def s_of(model: ActuatorModel, gains: Gains, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x3: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x1_ref: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    eq (17)
    """
def table_metrics(ref: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], supply_cmd: typing.Annotated[numpy.typing.ArrayLike, numpy.int8], exhaust_cmd: typing.Annotated[numpy.typing.ArrayLike, numpy.int8], air_in: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], air_out: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], bands: MetricBands) -> dict:
    """
    The batch table's metrics of a run's samples (clutchctl.batch.run_metrics, bit for bit); a dict.
    """
@typing.overload
def to_string(law: Law) -> str:
    """
    'off', 'local' or 'global'
    """
@typing.overload
def to_string(reason: OffReason) -> str:
    """
    'none', 'dead_band', ...: why a tick gave no command from a law
    """
def tune_malloc() -> bool:
    """
    Sets glibc's malloc thresholds for the whole process, so that the log a run frees is reused by the next run instead of going back to the kernel and being faulted in again (0.35-0.45 ms of a 3 ms simulate; docs/PERFORMANCE.md): blocks up to 4 MiB from the heap, up to 8 MiB of free heap kept per malloc arena, glibc's dynamic adjustment off. Importing clutchctl does not call it; the clutchctl command does, for itself. True when set; False without glibc, when glibc refused a value, or with CLUTCHCTL_MALLOPT=0 in the environment.
    """
def valve_flows(plant: Plant, x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x3: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], u1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], u2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    (2, n) array: mass flow [kg/s] through the supply valve into the chamber and through the exhaust valve out of it, at x1 [m], x3 [J] with openings u1, u2 (Plant::flows, the supply pressure plant.supply_pressure)
    """
def valveset_controller(valveset: typing.SupportsInt | typing.SupportsIndex, type: ControllerType = ...) -> ControllerParams:
    ...
def valveset_model(valveset: typing.SupportsInt | typing.SupportsIndex) -> ActuatorModel:
    ...
@typing.overload
def valveset_plant(valveset: typing.SupportsInt | typing.SupportsIndex, realistic: bool = False) -> PlantParams:
    ...
@typing.overload
def valveset_plant(valveset: typing.SupportsInt | typing.SupportsIndex, preset: PlantPreset) -> PlantParams:
    """
    plant preset: paper, realistic (Table II/IV valves) or truck
    """
EXHAUST_VALVE_FLOW_LPS: float = 16.0
FILTER_POLE: float = 40.0
VALVESET2_MIN_OPEN_INTERVAL: float = 0.02
VALVE_FLOW_LPS: float = 14.0
