"""
deploy node logic: ControllerNode, PlantNode, clutchd's config
"""
from __future__ import annotations
import clutchctl._core
import clutchctl._core.can
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['BusEvent', 'CanIds', 'ControllerNode', 'ControllerNodeConfig', 'ControllerTick', 'DriftParams', 'E2EParams', 'E2EWindowParams', 'EscalationParams', 'FAULT_BITS', 'PlantNode', 'PlantNodeConfig', 'RATIONALITY_FAULTS', 'RationalityParams', 'Recovery', 'RxResult', 'SafeState', 'TRIP_FAULTS', 'TrackingParams', 'XCP_CRO_ID', 'XCP_DTO_ID', 'XcpSlave', 'apply_belief', 'config_keys', 'load_calibrated_plant', 'load_config', 'parse_config', 'run_node_loop']
class SafeState:
    """
    Members:
    
      HOLD
    
      EXHAUST
    """
    EXHAUST: typing.ClassVar[SafeState]
    HOLD: typing.ClassVar[SafeState]
    __members__: typing.ClassVar[dict[str, SafeState]]
    @typing.overload
    def __eq__(self, other: SafeState) -> bool:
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
    def __ne__(self, other: SafeState) -> bool:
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
class Recovery:
    """
    Members:
    
      AUTO
    
      ENABLE_TOGGLE
    """
    AUTO: typing.ClassVar[Recovery]
    ENABLE_TOGGLE: typing.ClassVar[Recovery]
    __members__: typing.ClassVar[dict[str, Recovery]]
    @typing.overload
    def __eq__(self, other: Recovery) -> bool:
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
    def __ne__(self, other: Recovery) -> bool:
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
class RxResult:
    """
    Members:
    
      ACCEPTED
    
      IGNORED
    
      BAD_DLC
    
      BAD_CRC
    
      BAD_COUNTER
    
      OUT_OF_RANGE
    
      AUTH_PENDING
    
      UNAUTHENTICATED
    """
    ACCEPTED: typing.ClassVar[RxResult]
    AUTH_PENDING: typing.ClassVar[RxResult]
    BAD_COUNTER: typing.ClassVar[RxResult]
    BAD_CRC: typing.ClassVar[RxResult]
    BAD_DLC: typing.ClassVar[RxResult]
    IGNORED: typing.ClassVar[RxResult]
    OUT_OF_RANGE: typing.ClassVar[RxResult]
    UNAUTHENTICATED: typing.ClassVar[RxResult]
    __members__: typing.ClassVar[dict[str, RxResult]]
    @typing.overload
    def __eq__(self, other: RxResult) -> bool:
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
    def __ne__(self, other: RxResult) -> bool:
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
class BusEvent:
    """
    Members:
    
      ERROR_PASSIVE
    
      BUS_OFF
    
      RESTARTED
    
      TX_FAILED
    
      TX_OK
    """
    BUS_OFF: typing.ClassVar[BusEvent]
    ERROR_PASSIVE: typing.ClassVar[BusEvent]
    RESTARTED: typing.ClassVar[BusEvent]
    TX_FAILED: typing.ClassVar[BusEvent]
    TX_OK: typing.ClassVar[BusEvent]
    __members__: typing.ClassVar[dict[str, BusEvent]]
    @typing.overload
    def __eq__(self, other: BusEvent) -> bool:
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
    def __ne__(self, other: BusEvent) -> bool:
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
class CanIds:
    """
    CAN identifiers of a deployment (defaults: the DBC)
    """
    def __init__(self) -> None:
        ...
    @property
    def load_estimate(self) -> int:
        """
        controller IV's load estimate frame
        """
    @load_estimate.setter
    def load_estimate(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference(self) -> int:
        ...
    @reference.setter
    def reference(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor(self) -> int:
        ...
    @sensor.setter
    def sensor(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def status(self) -> int:
        ...
    @status.setter
    def status(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def supervisor(self) -> int:
        """
        the supervisor's state frame
        """
    @supervisor.setter
    def supervisor(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def valve_cmd(self) -> int:
        ...
    @valve_cmd.setter
    def valve_cmd(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class E2EWindowParams:
    """
    one stream's E2E state machine, two-sender and loss windows [frames]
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
    def loss_limit(self) -> int:
        """
        lost frames in it that trip (persistent frame loss), in [1, 3570]
        """
    @loss_limit.setter
    def loss_limit(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def loss_window(self) -> int:
        """
        received frames over which lost frames are counted, in [1, 255]
        """
    @loss_window.setter
    def loss_window(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_error_init(self) -> int:
        """
        errors in the window above which Init turns Invalid (MaxErrorStateInit), in [0, 63]
        """
    @max_error_init.setter
    def max_error_init(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_error_invalid(self) -> int:
        """
        errors in the window Invalid to Valid tolerates (MaxErrorStateInvalid), in [0, 63]
        """
    @max_error_invalid.setter
    def max_error_invalid(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_error_valid(self) -> int:
        """
        errors in the window Valid tolerates (MaxErrorStateValid), in [0, 63]
        """
    @max_error_valid.setter
    def max_error_valid(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_ok_init(self) -> int:
        """
        OK frames in the window that take Init to Valid (MinOkStateInit), in [1, 63]
        """
    @min_ok_init.setter
    def min_ok_init(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_ok_invalid(self) -> int:
        """
        OK frames in the window that take Invalid to Valid (MinOkStateInvalid), in [1, 63]
        """
    @min_ok_invalid.setter
    def min_ok_invalid(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_ok_valid(self) -> int:
        """
        OK frames in the window Valid needs (MinOkStateValid), in [1, 63]
        """
    @min_ok_valid.setter
    def min_ok_valid(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sender_limit(self) -> int:
        """
        conflicting duplicates (same counter, other content) or counter jumps back in it that mean two senders, in [1, 63]
        """
    @sender_limit.setter
    def sender_limit(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sender_window(self) -> int:
        """
        frames over which two-sender evidence is counted, in [1, 63]
        """
    @sender_window.setter
    def sender_window(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def window_size(self) -> int:
        """
        E2E state machine window (WindowSize) [frames], in [1, 63]
        """
    @window_size.setter
    def window_size(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class E2EParams:
    """
    E2E supervision: CRC variant, sensor and reference windows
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
    def profile(self) -> clutchctl._core.can.E2EProfile:
        """
        E2E CRC variant: clutchctl (CRC-8 SAE J1850, init and xor 0xFF) or autosar_p1 (AUTOSAR E2E profile 1: init and xor 0x00); same byte positions, "clutchctl" or "autosar_p1"
        """
    @profile.setter
    def profile(self, arg0: clutchctl._core.can.E2EProfile) -> None:
        ...
    @property
    def reference(self) -> E2EWindowParams:
        """
        the reference stream's E2E windows
        """
    @reference.setter
    def reference(self, arg0: E2EWindowParams) -> None:
        ...
    @property
    def sensor(self) -> E2EWindowParams:
        """
        the sensor stream's E2E windows
        """
    @sensor.setter
    def sensor(self, arg0: E2EWindowParams) -> None:
        ...
class EscalationParams:
    """
    escalation of persistent loop overruns [ticks]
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
    def bus_limit(self) -> int:
        """
        bus events in the window that latch the safe state until the TCU's enable = 0, in [1, 1000]
        """
    @bus_limit.setter
    def bus_limit(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def bus_window(self) -> int:
        """
        ticks over which bus events (bus-off, error passive, failed sends) are counted, in [1, 1000]
        """
    @bus_window.setter
    def bus_window(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def overrun_limit(self) -> int:
        """
        ticks with an overrun in the window that trip, in [1, 1000]
        """
    @overrun_limit.setter
    def overrun_limit(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def overrun_window(self) -> int:
        """
        ticks over which loop overruns are counted, in [1, 1000]
        """
    @overrun_window.setter
    def overrun_window(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class RationalityParams:
    """
    the rationality monitors' bounds (docs/SAFETY.md), SI units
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
    def close_pipeline_ticks(self) -> int:
        """
        ticks from a closing command to the end of its air, in [0, 30]
        """
    @close_pipeline_ticks.setter
    def close_pipeline_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def confirm_ticks(self) -> int:
        """
        consecutive violations that set a stuck fault, in [1, 1000]
        """
    @confirm_ticks.setter
    def confirm_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def enabled(self) -> bool:
        """
        rationality monitors on
        """
    @enabled.setter
    def enabled(self, arg0: bool) -> None:
        ...
    @property
    def flow_max_factor(self) -> float:
        """
        largest valve flow, of the rated Umax, in [1, 100]
        """
    @flow_max_factor.setter
    def flow_max_factor(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def flow_min_factor(self) -> float:
        """
        surest valve flow, of the orifice flow from ps_min, in (0, 1]
        """
    @flow_min_factor.setter
    def flow_min_factor(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_band(self) -> float:
        """
        force a piston may hold at rest against [N], in [0, 100000] N
        """
    @friction_band.setter
    def friction_band(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def observer_gain(self) -> float:
        """
        x3 observer correction per tick, in (0, 1]
        """
    @observer_gain.setter
    def observer_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def observer_threshold(self) -> float:
        """
        x3 observer innovation that counts [J], in (0, 1e+06] J
        """
    @observer_threshold.setter
    def observer_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def observer_ticks(self) -> int:
        """
        consecutive ticks above it that set the fault, in [1, 60000]
        """
    @observer_ticks.setter
    def observer_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def open_pipeline_ticks(self) -> int:
        """
        ticks from an opening command to its air in the sample, in [0, 30]
        """
    @open_pipeline_ticks.setter
    def open_pipeline_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def p_band(self) -> float:
        """
        pressure reading noise + quantisation band [Pa], in (0, 1e+06] Pa
        """
    @p_band.setter
    def p_band(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ps_min_fraction(self) -> float:
        """
        lowest supply pressure relied on, of model.PS, in (0, 1]
        """
    @ps_min_fraction.setter
    def ps_min_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_margin(self) -> float:
        """
        factor on the model's largest position and pressure rates, in [1, 100]
        """
    @rate_margin.setter
    def rate_margin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stop_margin(self) -> float:
        """
        distance from a dead stop where the stop may take any force [m], in [0, 0.1] m
        """
    @stop_margin.setter
    def stop_margin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def window_ticks(self) -> int:
        """
        air balance window (stuck-at), in [2, 64]
        """
    @window_ticks.setter
    def window_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_band(self) -> float:
        """
        position reading noise + quantisation band [m], in (0, 0.1] m
        """
    @x1_band.setter
    def x1_band(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class TrackingParams:
    """
    the tracking monitor (docs/SAFETY.md)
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
    def creep_confirm(self) -> float:
        """
        how long a creep or a force creep must be seen before it trips [s], in [0, 10] s
        """
    @creep_confirm.setter
    def creep_confirm(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def creep_rate(self) -> float:
        """
        off the target and moving away from it faster than this over creep_window trips [m/s], in (0, 0.1] m/s
        """
    @creep_rate.setter
    def creep_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def creep_window(self) -> float:
        """
        the creep's part is a quarter of this: five parts, each of the four steps between them must show it [s], in [0.004, 2] s
        """
    @creep_window.setter
    def creep_window(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def enabled(self) -> bool:
        """
        tracking monitor on
        """
    @enabled.setter
    def enabled(self, arg0: bool) -> None:
        ...
    @property
    def error_band(self) -> float:
        """
        position error off the target that counts [m], in (0, 0.025] m
        """
    @error_band.setter
    def error_band(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_band(self) -> float:
        """
        change of the readings' force balance against a creeping piston's motion that trips [N], in [0, 100000] N
        """
    @force_band.setter
    def force_band(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_rate(self) -> float:
        """
        the force creep asks the piston to move away from its target faster than this in every part [m/s], in [0, 0.1] m/s
        """
    @force_rate.setter
    def force_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def force_window(self) -> float:
        """
        the time over which the force creep is measured (five parts; 0: that rule off) [s], in [0, 2] s
        """
    @force_window.setter
    def force_window(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def load_tolerance(self) -> float:
        """
        fraction by which the real load may differ from the model's (the limit's flows at those pressures), in [0, 0.9]
        """
    @load_tolerance.setter
    def load_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def time_margin(self) -> float:
        """
        factor on the full stroke's time at the surest valve flow: ticks commanded towards the target while off it beyond that trip, in [1, 100]
        """
    @time_margin.setter
    def time_margin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class DriftParams:
    """
    the slow-drift monitor (docs/SAFETY.md)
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
    def enabled(self) -> bool:
        """
        slow-drift monitor on
        """
    @enabled.setter
    def enabled(self, arg0: bool) -> None:
        ...
    @property
    def leak_rate(self) -> float:
        """
        change of p V(x1) with both valves closed the actuator may show [J/s], in [0, 10000] J/s
        """
    @leak_rate.setter
    def leak_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def threshold_bands(self) -> float:
        """
        CUSUM threshold, in readings' bands of p V(x1), in [1, 1000]
        """
    @threshold_bands.setter
    def threshold_bands(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ControllerNodeConfig:
    """
    controller node configuration, SI units
    """
    ids: CanIds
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
        ...
    @property
    def controller(self) -> clutchctl._core.ControllerParams:
        """
        the controller: law, model, gains, valve timing, plausible readings
        """
    @controller.setter
    def controller(self, arg0: clutchctl._core.ControllerParams) -> None:
        ...
    @property
    def drift(self) -> DriftParams:
        """
        the slow-drift monitor (docs/SAFETY.md)
        """
    @drift.setter
    def drift(self, arg0: DriftParams) -> None:
        ...
    @property
    def e2e(self) -> E2EParams:
        """
        the E2E windows and CRC variant (docs/SAFETY.md)
        """
    @e2e.setter
    def e2e(self, arg0: E2EParams) -> None:
        ...
    @property
    def e2e_error_limit(self) -> int:
        """
        rejected frames of one stream in a row that trip, in [1, 1000]
        """
    @e2e_error_limit.setter
    def e2e_error_limit(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def escalation(self) -> EscalationParams:
        """
        escalation of overruns and bus trouble (docs/SAFETY.md)
        """
    @escalation.setter
    def escalation(self, arg0: EscalationParams) -> None:
        ...
    @property
    def rationality(self) -> RationalityParams:
        """
        the rationality monitors (docs/SAFETY.md)
        """
    @rationality.setter
    def rationality(self, arg0: RationalityParams) -> None:
        ...
    @property
    def recovery(self) -> Recovery:
        """
        how the safe state ends: auto, or enable_toggle (also the TCU's enable 0 -> 1), "auto" or "enable_toggle"
        """
    @recovery.setter
    def recovery(self, arg0: Recovery) -> None:
        ...
    @property
    def recovery_frames(self) -> int:
        """
        plausible sensor frames in a row needed to recover, in [1, 60000]
        """
    @recovery_frames.setter
    def recovery_frames(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_max_delta(self) -> int:
        """
        the same for the reference, in [1, 14]
        """
    @reference_max_delta.setter
    def reference_max_delta(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_timeout(self) -> float:
        """
        no accepted reference frame for longer: ReferenceTimeout (5 reference periods) [s], in [0.001, 10] s
        """
    @reference_timeout.setter
    def reference_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def safe_state(self) -> SafeState:
        """
        valves in the safe state: hold (both closed) or exhaust, "hold" or "exhaust"
        """
    @safe_state.setter
    def safe_state(self, arg0: SafeState) -> None:
        ...
    @property
    def sensor_max_delta(self) -> int:
        """
        sensor counter jump accepted (delta - 1 frames lost), in [1, 14]
        """
    @sensor_max_delta.setter
    def sensor_max_delta(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_timeout(self) -> float:
        """
        no accepted sensor frame for longer: SensorTimeout [s], in [0.001, 10] s
        """
    @sensor_timeout.setter
    def sensor_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stale_hold_ticks(self) -> int:
        """
        ticks without a new sensor sample that hold the last command; then both close (below sensor_timeout / period), in [0, 9999]
        """
    @stale_hold_ticks.setter
    def stale_hold_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def status_every(self) -> int:
        """
        status frame period [ticks = ms], in [1, 60000]
        """
    @status_every.setter
    def status_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def tracking(self) -> TrackingParams:
        """
        the tracking monitor (docs/SAFETY.md)
        """
    @tracking.setter
    def tracking(self, arg0: TrackingParams) -> None:
        ...
class ControllerTick:
    @property
    def active(self) -> int:
        """
        fault:: bits present now
        """
    @property
    def cmd(self) -> clutchctl._core.ValveCommand:
        ...
    @property
    def ctrl(self) -> clutchctl._core.ControllerOutput:
        ...
    @property
    def enabled(self) -> bool:
        ...
    @property
    def load(self) -> typing.Any:
        """
        8 bytes (controller IV's load estimate, with the status) or None
        """
    @property
    def load_id(self) -> int:
        ...
    @property
    def safe(self) -> bool:
        ...
    @property
    def status(self) -> typing.Any:
        """
        8 bytes or None
        """
    @property
    def status_id(self) -> int:
        ...
    @property
    def supervisor(self) -> typing.Any:
        """
        8 bytes (the supervisor's state, with the status) or None
        """
    @property
    def supervisor_id(self) -> int:
        ...
    @property
    def valve(self) -> bytes:
        """
        8 bytes
        """
    @property
    def valve_id(self) -> int:
        ...
class ControllerNode:
    """
    clutchd's node logic (cpp/node/controller_node.hpp)
    """
    def __init__(self, config: ControllerNodeConfig) -> None:
        ...
    def load_estimate(self) -> clutchctl._core.LoadEstimate:
        """
        controller IV's load estimate (p_std at the latest reference)
        """
    def on_bus_event(self, event: BusEvent) -> None:
        ...
    def on_frame(self, can_id: typing.SupportsInt | typing.SupportsIndex, data: bytes, now_ns: typing.SupportsInt | typing.SupportsIndex) -> RxResult:
        ...
    def on_timing(self, lateness_ns: typing.SupportsInt | typing.SupportsIndex, overruns_total: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def set_load_estimate(self, estimate: clutchctl._core.LoadEstimate) -> None:
        """
        start controller IV from a saved estimate (clamped into load_range)
        """
    def shutdown_frame(self) -> tuple[int, bytes]:
        """
        (id, bytes): both valves closed
        """
    def tick(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> ControllerTick:
        ...
    @property
    def active_type(self) -> clutchctl._core.can.TypeCode:
        ...
    @property
    def config(self) -> ControllerNodeConfig:
        """
        a copy of the configuration (fixed at construction)
        """
    @property
    def safe(self) -> bool:
        ...
    @property
    def stats(self) -> dict:
        ...
    @property
    def supervisor_state(self) -> clutchctl._core.can.SupervisorFrame:
        """
        what the next supervisor frame carries (E2E states, window counts, escalation)
        """
class PlantNodeConfig:
    """
    plant node configuration, SI units
    """
    ids: CanIds
    plant: clutchctl._core.PlantParams
    def __init__(self) -> None:
        ...
    def validate(self) -> str:
        ...
    @property
    def e2e_profile(self) -> clutchctl._core.can.E2EProfile:
        """
        the E2E CRC variant, as the controller's
        """
    @e2e_profile.setter
    def e2e_profile(self, arg0: clutchctl._core.can.E2EProfile) -> None:
        ...
    @property
    def valve_max_delta(self) -> int:
        ...
    @valve_max_delta.setter
    def valve_max_delta(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def valve_timeout(self) -> float:
        """
        [s]
        """
    @valve_timeout.setter
    def valve_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PlantNode:
    """
    clutch-plant's node logic (cpp/node/plant_node.hpp)
    """
    def __init__(self, config: PlantNodeConfig) -> None:
        ...
    def on_frame(self, can_id: typing.SupportsInt | typing.SupportsIndex, data: bytes, now_ns: typing.SupportsInt | typing.SupportsIndex) -> RxResult:
        ...
    def tick(self, now_ns: typing.SupportsInt | typing.SupportsIndex, periods: typing.SupportsInt | typing.SupportsIndex = 1) -> tuple[int, bytes]:
        """
        advance `periods` periods, then the sensor frame (id, bytes)
        """
    @property
    def air_in(self) -> float:
        """
        [kg]
        """
    @property
    def air_out(self) -> float:
        """
        [kg]
        """
    @property
    def command(self) -> clutchctl._core.ValveCommand:
        ...
    @property
    def config(self) -> PlantNodeConfig:
        """
        a copy of the configuration (fixed at construction)
        """
    @property
    def exhaust_open(self) -> bool:
        ...
    @property
    def pressure(self) -> float:
        """
        [Pa]
        """
    @property
    def state(self) -> tuple[float, float, float]:
        """
        (x1 [m], x2 [m/s], x3 [J])
        """
    @property
    def stats(self) -> dict:
        ...
    @property
    def supply_open(self) -> bool:
        ...
    @property
    def time(self) -> float:
        """
        simulated [s]
        """
class XcpSlave:
    """
    XCP on CAN slave of a ControllerNode (cpp/node/xcp.hpp, docs/XCP.md)
    """
    signals: typing.ClassVar[list] = [{'name': 'tick', 'unit': '', 'address': 65536, 'type': 'ULONG', 'size': 4, 'doc': 'node ticks since start (1 ms each)'}, {'name': 'x1', 'unit': 'm', 'address': 65540, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'position, the latest accepted sensor sample'}, {'name': 'p', 'unit': 'Pa', 'address': 65544, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'absolute chamber pressure, the latest accepted sensor sample'}, {'name': 'ref', 'unit': 'm', 'address': 65548, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'position reference, the latest accepted reference frame'}, {'name': 'x2_hat', 'unit': 'm/s', 'address': 65552, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'velocity estimate the law used'}, {'name': 'x3', 'unit': 'J', 'address': 65556, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'x3 = p V(x1)'}, {'name': 'x3_err', 'unit': 'J', 'address': 65560, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'x3 - x3*'}, {'name': 'z1', 'unit': 'm', 'address': 65564, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'backstepping z1'}, {'name': 'z2', 'unit': 'm/s', 'address': 65568, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'backstepping z2'}, {'name': 'z3', 'unit': '', 'address': 65572, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'backstepping z3'}, {'name': 'V1', 'unit': '', 'address': 65576, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'Lyapunov function of law I, eq (4)'}, {'name': 'V2', 'unit': '', 'address': 65580, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'Lyapunov function of law II, eq (14)'}, {'name': 's', 'unit': '', 'address': 65584, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'switching function of law II'}, {'name': 'Kl_hat', 'unit': 'N', 'address': 65588, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'controller IV: load estimate Kl (NaN for the others)'}, {'name': 'Ml_hat', 'unit': 'N/m', 'address': 65592, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'controller IV: load estimate Ml'}, {'name': 'Ll_hat', 'unit': '1/m', 'address': 65596, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'controller IV: load estimate Ll'}, {'name': 'Fc_hat', 'unit': 'N', 'address': 65600, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'controller IV: Coulomb friction estimate'}, {'name': 'p_eq_std', 'unit': 'Pa', 'address': 65604, 'type': 'FLOAT32_IEEE', 'size': 4, 'doc': 'controller IV: std of the equilibrium pressure estimate'}, {'name': 'faults', 'unit': '', 'address': 65608, 'type': 'UWORD', 'size': 2, 'doc': 'fault conditions present (STS_FaultCode bits)'}, {'name': 'w', 'unit': '', 'address': 65610, 'type': 'SBYTE', 'size': 1, 'doc': "the law's command before dead band and timing (+1 supply, -1 exhaust)"}, {'name': 'supply', 'unit': '', 'address': 65611, 'type': 'UBYTE', 'size': 1, 'doc': 'supply valve commanded open'}, {'name': 'exhaust', 'unit': '', 'address': 65612, 'type': 'UBYTE', 'size': 1, 'doc': 'exhaust valve commanded open'}, {'name': 'law', 'unit': '', 'address': 65613, 'type': 'UBYTE', 'size': 1, 'doc': 'active law: 0 off, 1 local, 2 global'}, {'name': 'reason', 'unit': '', 'address': 65614, 'type': 'UBYTE', 'size': 1, 'doc': 'why the valves are off (OffReason)'}, {'name': 'iv_mode', 'unit': '', 'address': 65615, 'type': 'UBYTE', 'size': 1, 'doc': "controller IV's mode (RobustMode)"}, {'name': 'timing_limited', 'unit': '', 'address': 65616, 'type': 'UBYTE', 'size': 1, 'doc': 'the valve timing limits changed the command'}, {'name': 'safe', 'unit': '', 'address': 65617, 'type': 'UBYTE', 'size': 1, 'doc': 'the node is in its safe state'}, {'name': 'enabled', 'unit': '', 'address': 65618, 'type': 'UBYTE', 'size': 1, 'doc': 'a valid reference with enable = 1 is in force'}, {'name': 'type', 'unit': '', 'address': 65619, 'type': 'UBYTE', 'size': 1, 'doc': 'active controller: 1 I .. 4 IV, 5 PID, 6 SMC'}]
    def __init__(self, node: ControllerNode, cro_id: typing.SupportsInt | typing.SupportsIndex = 2032, dto_id: typing.SupportsInt | typing.SupportsIndex = 2033) -> None:
        ...
    def a2l(self, version: str = '', bitrate: typing.SupportsInt | typing.SupportsIndex = 1000000) -> str:
        """
        the A2L text (cpp/node/a2l.hpp)
        """
    def on_frame(self, can_id: typing.SupportsInt | typing.SupportsIndex, data: bytes) -> bool:
        """
        queue a frame if it is the CRO (True), else False
        """
    def pop_writes(self) -> list:
        """
        the accepted calibration writes since the last call, oldest first
        """
    def sample(self, tick: ControllerTick) -> list:
        """
        after the node's tick: the signals updated, the DAQ frames [(id, bytes)]
        """
    def service(self) -> list:
        """
        answer the queued commands (call between ticks): [(id, bytes)]
        """
    @property
    def connected(self) -> bool:
        ...
    @property
    def cro_id(self) -> int:
        ...
    @property
    def daq_running(self) -> bool:
        ...
    @property
    def dto_id(self) -> int:
        ...
    @property
    def params(self) -> list:
        """
        the calibration table: every leaf of ControllerParams
        """
    @property
    def stats(self) -> dict:
        ...
def apply_belief(controller: clutchctl._core.ControllerParams, plant: clutchctl._core.PlantParams) -> clutchctl._core.ControllerParams:
    """
    a copy of the controller parameters believing the plant: its model and IV's valves (controller.belief of clutchd)
    """
def config_keys() -> list[str]:
    """
    every key of clutchd's configuration file
    """
def load_calibrated_plant(path: str) -> tuple[int, clutchctl._core.PlantParams]:
    """
    (valveset, PlantParams) of a clutch.toml, as clutch-plant --plant reads it
    """
def load_config(path: str) -> ControllerNodeConfig:
    ...
def parse_config(text: str, filename: str = '<string>') -> ControllerNodeConfig:
    """
    clutchd's TOML configuration -> ControllerNodeConfig; ValueError naming key and line
    """
def run_node_loop(controller: ControllerNodeConfig, plant: PlantNodeConfig, ref: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], changes: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, clutchctl._core.PlantChange]] = []) -> dict:
    """
    the controller node and the plant twin in closed loop for the reference [m per 1 ms tick] (cpp/node/node_loop.hpp): the TCU sends it every 10 ms and acknowledges a latched trip; every trip, which monitor set it and the real piston then (trip_log: the first 64), the monitors' largest margins
    """
FAULT_BITS: dict = {'SensorTimeout': 1, 'SensorE2E': 2, 'ReferenceTimeout': 4, 'ReferenceE2E': 8, 'BadPosition': 16, 'BadPressure': 32, 'BadReference': 64, 'Overrun': 128, 'CanErrorPassive': 256, 'CanBusOff': 512, 'TxFailed': 1024, 'PositionRate': 2048, 'PressureRate': 4096, 'PositionStuck': 8192, 'PressureStuck': 16384, 'ModelInconsistent': 32768}
RATIONALITY_FAULTS: int = 63488
TRIP_FAULTS: int = 65151
XCP_CRO_ID: int = 2032
XCP_DTO_ID: int = 2033
