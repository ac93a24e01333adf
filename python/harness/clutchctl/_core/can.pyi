"""
CAN frame codec (can/clutchctl.dbc), SI units
"""
from __future__ import annotations
import numpy
import numpy.typing
import typing
__all__: list[str] = ['COUNTER_INVALID', 'COUNTER_MAX', 'CRC_INIT', 'CRC_POLY', 'CRC_XOR_OUT', 'CounterStatus', 'CounterTracker', 'DecodeStatus', 'E2EProfile', 'LOAD_ESTIMATE_ID', 'LawCode', 'LoadEstimateFrame', 'OffReasonCode', 'REFERENCE_ID', 'ReferenceFrame', 'RobustModeCode', 'SENSOR_ID', 'STATUS_ID', 'SUPERVISOR_ID', 'SensorFrame', 'StatusFrame', 'SupervisorFrame', 'TypeCode', 'VALVE_CMD_ID', 'ValveCmdFrame', 'check_counter', 'counter_delta', 'crc8_j1850', 'decode_load_estimate', 'decode_reference', 'decode_sensor', 'decode_sensor_many', 'decode_status', 'decode_supervisor', 'decode_valve_cmd', 'decode_valve_cmd_many', 'e2e_crc', 'encode', 'escalation_bits', 'fault_bits', 'frames', 'layout', 'next_counter']
class DecodeStatus:
    """
    Members:
    
      OK
    
      BAD_DLC
    
      BAD_CRC
    
      BAD_COUNTER
    
      OUT_OF_RANGE
    """
    BAD_COUNTER: typing.ClassVar[DecodeStatus]
    BAD_CRC: typing.ClassVar[DecodeStatus]
    BAD_DLC: typing.ClassVar[DecodeStatus]
    OK: typing.ClassVar[DecodeStatus]
    OUT_OF_RANGE: typing.ClassVar[DecodeStatus]
    __members__: typing.ClassVar[dict[str, DecodeStatus]]
    @typing.overload
    def __eq__(self, other: DecodeStatus) -> bool:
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
    def __ne__(self, other: DecodeStatus) -> bool:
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
class CounterStatus:
    """
    Members:
    
      INITIAL
    
      OK
    
      OK_SOME_LOST
    
      REPEATED
    
      WRONG_SEQUENCE
    
      INVALID
    """
    INITIAL: typing.ClassVar[CounterStatus]
    INVALID: typing.ClassVar[CounterStatus]
    OK: typing.ClassVar[CounterStatus]
    OK_SOME_LOST: typing.ClassVar[CounterStatus]
    REPEATED: typing.ClassVar[CounterStatus]
    WRONG_SEQUENCE: typing.ClassVar[CounterStatus]
    __members__: typing.ClassVar[dict[str, CounterStatus]]
    @typing.overload
    def __eq__(self, other: CounterStatus) -> bool:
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
    def __ne__(self, other: CounterStatus) -> bool:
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
class LawCode:
    """
    Members:
    
      OFF
    
      LOCAL
    
      GLOBAL
    """
    GLOBAL: typing.ClassVar[LawCode]
    LOCAL: typing.ClassVar[LawCode]
    OFF: typing.ClassVar[LawCode]
    __members__: typing.ClassVar[dict[str, LawCode]]
    @typing.overload
    def __eq__(self, other: LawCode) -> bool:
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
    def __ne__(self, other: LawCode) -> bool:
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
class OffReasonCode:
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
    BAD_POSITION: typing.ClassVar[OffReasonCode]
    BAD_PRESSURE: typing.ClassVar[OffReasonCode]
    BAD_REFERENCE: typing.ClassVar[OffReasonCode]
    BAD_VELOCITY: typing.ClassVar[OffReasonCode]
    DEAD_BAND: typing.ClassVar[OffReasonCode]
    HOLDING: typing.ClassVar[OffReasonCode]
    NEAR_ZERO: typing.ClassVar[OffReasonCode]
    NONE: typing.ClassVar[OffReasonCode]
    SETTLING: typing.ClassVar[OffReasonCode]
    __members__: typing.ClassVar[dict[str, OffReasonCode]]
    @typing.overload
    def __eq__(self, other: OffReasonCode) -> bool:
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
    def __ne__(self, other: OffReasonCode) -> bool:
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
class TypeCode:
    """
    Members:
    
      UNSPECIFIED
    
      LOCAL
    
      GLOBAL
    
      COMBINED
    
      ROBUST
    
      PID
    
      SMC
    """
    COMBINED: typing.ClassVar[TypeCode]
    GLOBAL: typing.ClassVar[TypeCode]
    LOCAL: typing.ClassVar[TypeCode]
    PID: typing.ClassVar[TypeCode]
    ROBUST: typing.ClassVar[TypeCode]
    SMC: typing.ClassVar[TypeCode]
    UNSPECIFIED: typing.ClassVar[TypeCode]
    __members__: typing.ClassVar[dict[str, TypeCode]]
    @typing.overload
    def __eq__(self, other: TypeCode) -> bool:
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
    def __ne__(self, other: TypeCode) -> bool:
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
class RobustModeCode:
    """
    Members:
    
      SETTLE
    
      MOVE
    
      PULSE
    
      HOLD
    
      RELEASE
    """
    HOLD: typing.ClassVar[RobustModeCode]
    MOVE: typing.ClassVar[RobustModeCode]
    PULSE: typing.ClassVar[RobustModeCode]
    RELEASE: typing.ClassVar[RobustModeCode]
    SETTLE: typing.ClassVar[RobustModeCode]
    __members__: typing.ClassVar[dict[str, RobustModeCode]]
    @typing.overload
    def __eq__(self, other: RobustModeCode) -> bool:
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
    def __ne__(self, other: RobustModeCode) -> bool:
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
class E2EProfile:
    """
    the E2E CRC variant (same byte positions)
    
    Members:
    
      CLUTCHCTL
    
      AUTOSAR_P1
    """
    AUTOSAR_P1: typing.ClassVar[E2EProfile]
    CLUTCHCTL: typing.ClassVar[E2EProfile]
    __members__: typing.ClassVar[dict[str, E2EProfile]]
    @typing.overload
    def __eq__(self, other: E2EProfile) -> bool:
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
    def __ne__(self, other: E2EProfile) -> bool:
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
class SensorFrame:
    def __init__(self, x1_m: typing.SupportsFloat | typing.SupportsIndex = 0.0, p_pa: typing.SupportsFloat | typing.SupportsIndex = 109500.0, counter: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def counter(self) -> int:
        ...
    @counter.setter
    def counter(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def p_pa(self) -> float:
        """
        absolute pressure [Pa]
        """
    @p_pa.setter
    def p_pa(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_m(self) -> float:
        """
        position [m]
        """
    @x1_m.setter
    def x1_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ValveCmdFrame:
    exhaust: bool
    supply: bool
    def __init__(self, supply: bool = False, exhaust: bool = False, counter: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def counter(self) -> int:
        ...
    @counter.setter
    def counter(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ReferenceFrame:
    enable: bool
    type_request: TypeCode
    def __init__(self, x1_ref_m: typing.SupportsFloat | typing.SupportsIndex = 0.0, enable: bool = False, type_request: TypeCode = ..., counter: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def counter(self) -> int:
        ...
    @counter.setter
    def counter(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def x1_ref_m(self) -> float:
        """
        reference position [m]
        """
    @x1_ref_m.setter
    def x1_ref_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class StatusFrame:
    controller_type: TypeCode
    enabled: bool
    law: LawCode
    off_reason: OffReasonCode
    timing_limited: bool
    def __init__(self, law: LawCode = ..., enabled: bool = False, timing_limited: bool = False, off_reason: OffReasonCode = ..., controller_type: TypeCode = ..., faults: typing.SupportsInt | typing.SupportsIndex = 0, overruns: typing.SupportsInt | typing.SupportsIndex = 0, max_lateness_s: typing.SupportsFloat | typing.SupportsIndex = 0.0, sensor_rx_errors: typing.SupportsInt | typing.SupportsIndex = 0, reference_rx_errors: typing.SupportsInt | typing.SupportsIndex = 0, counter: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def counter(self) -> int:
        ...
    @counter.setter
    def counter(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def faults(self) -> int:
        ...
    @faults.setter
    def faults(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_lateness_s(self) -> float:
        """
        [s]
        """
    @max_lateness_s.setter
    def max_lateness_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def overruns(self) -> int:
        ...
    @overruns.setter
    def overruns(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_rx_errors(self) -> int:
        ...
    @reference_rx_errors.setter
    def reference_rx_errors(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_rx_errors(self) -> int:
        ...
    @sensor_rx_errors.setter
    def sensor_rx_errors(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class LoadEstimateFrame:
    """
    controller IV's load estimate (ID 0x181)
    """
    mode: RobustModeCode
    def __init__(self, mode: RobustModeCode = ..., updates: typing.SupportsInt | typing.SupportsIndex = 0, Kl_n: typing.SupportsFloat | typing.SupportsIndex = 0.0, Ml_n_per_m: typing.SupportsFloat | typing.SupportsIndex = 0.0, Ll_per_m: typing.SupportsFloat | typing.SupportsIndex = 0.0, Fc_n: typing.SupportsFloat | typing.SupportsIndex = 0.0, p_eq_std_pa: typing.SupportsFloat | typing.SupportsIndex = 0.0, counter: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def Fc_n(self) -> float:
        """
        [N]
        """
    @Fc_n.setter
    def Fc_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Kl_n(self) -> float:
        """
        [N]
        """
    @Kl_n.setter
    def Kl_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ll_per_m(self) -> float:
        """
        [1/m]
        """
    @Ll_per_m.setter
    def Ll_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def Ml_n_per_m(self) -> float:
        """
        [N/m]
        """
    @Ml_n_per_m.setter
    def Ml_n_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def counter(self) -> int:
        ...
    @counter.setter
    def counter(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def p_eq_std_pa(self) -> float:
        """
        [Pa]
        """
    @p_eq_std_pa.setter
    def p_eq_std_pa(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def updates(self) -> int:
        """
        rest points used, saturating at 15
        """
    @updates.setter
    def updates(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class SupervisorFrame:
    """
    the supervisor's state (ID 0x182), with the status
    """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def counter(self) -> int:
        ...
    @counter.setter
    def counter(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def escalation(self) -> int:
        """
        escalation bits present now
        """
    @escalation.setter
    def escalation(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def overrun_ticks(self) -> int:
        ...
    @overrun_ticks.setter
    def overrun_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_e2e_state(self) -> int:
        ...
    @reference_e2e_state.setter
    def reference_e2e_state(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_errors(self) -> int:
        ...
    @reference_errors.setter
    def reference_errors(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_ok(self) -> int:
        ...
    @reference_ok.setter
    def reference_ok(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_e2e_state(self) -> int:
        """
        0 NoData, 1 Init, 2 Valid, 3 Invalid
        """
    @sensor_e2e_state.setter
    def sensor_e2e_state(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_errors(self) -> int:
        ...
    @sensor_errors.setter
    def sensor_errors(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_lost(self) -> int:
        ...
    @sensor_lost.setter
    def sensor_lost(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_ok(self) -> int:
        ...
    @sensor_ok.setter
    def sensor_ok(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class CounterTracker:
    def __init__(self, max_delta: typing.SupportsInt | typing.SupportsIndex = 1) -> None:
        ...
    def reset(self) -> None:
        ...
    def update(self, received: typing.SupportsInt | typing.SupportsIndex) -> CounterStatus:
        ...
    @property
    def lost(self) -> int:
        ...
    @property
    def max_delta(self) -> int:
        ...
def check_counter(last: typing.SupportsInt | typing.SupportsIndex, received: typing.SupportsInt | typing.SupportsIndex, max_delta: typing.SupportsInt | typing.SupportsIndex = 1) -> CounterStatus:
    ...
def counter_delta(last: typing.SupportsInt | typing.SupportsIndex, received: typing.SupportsInt | typing.SupportsIndex) -> int:
    ...
def crc8_j1850(data: bytes) -> int:
    """
    CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF)
    """
def decode_load_estimate(data: bytes, dlc: typing.SupportsInt | typing.SupportsIndex | None = None, profile: E2EProfile = ...) -> tuple[DecodeStatus, LoadEstimateFrame]:
    """
    (DecodeStatus, frame); dlc defaults to len(data)
    """
def decode_reference(data: bytes, dlc: typing.SupportsInt | typing.SupportsIndex | None = None, profile: E2EProfile = ...) -> tuple[DecodeStatus, ReferenceFrame]:
    """
    (DecodeStatus, frame); dlc defaults to len(data)
    """
def decode_sensor(data: bytes, dlc: typing.SupportsInt | typing.SupportsIndex | None = None, profile: E2EProfile = ...) -> tuple[DecodeStatus, SensorFrame]:
    """
    (DecodeStatus, frame); dlc defaults to len(data)
    """
def decode_sensor_many(data: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], dlc: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], profile: E2EProfile = ...) -> dict[str, numpy.ndarray]:
    """
    decode of each row of an (n, 8) uint8 array with its dlc: a dict of arrays, 'status' (DecodeStatus values as int8) and the frame's fields
    """
def decode_status(data: bytes, dlc: typing.SupportsInt | typing.SupportsIndex | None = None, profile: E2EProfile = ...) -> tuple[DecodeStatus, StatusFrame]:
    """
    (DecodeStatus, frame); dlc defaults to len(data)
    """
def decode_supervisor(data: bytes, dlc: typing.SupportsInt | typing.SupportsIndex | None = None, profile: E2EProfile = ...) -> tuple[DecodeStatus, SupervisorFrame]:
    """
    (DecodeStatus, frame); dlc defaults to len(data)
    """
def decode_valve_cmd(data: bytes, dlc: typing.SupportsInt | typing.SupportsIndex | None = None, profile: E2EProfile = ...) -> tuple[DecodeStatus, ValveCmdFrame]:
    """
    (DecodeStatus, frame); dlc defaults to len(data)
    """
def decode_valve_cmd_many(data: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], dlc: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], profile: E2EProfile = ...) -> dict[str, numpy.ndarray]:
    """
    decode of each row of an (n, 8) uint8 array with its dlc: a dict of arrays, 'status' (DecodeStatus values as int8) and the frame's fields
    """
def e2e_crc(data_id: typing.SupportsInt | typing.SupportsIndex, data: bytes, profile: E2EProfile = ...) -> int:
    """
    E2E CRC over Data ID (low, high) and data[1..7]
    """
@typing.overload
def encode(frame: SensorFrame, profile: E2EProfile = ...) -> bytes:
    """
    8 data bytes, counter and CRC included
    """
@typing.overload
def encode(frame: ValveCmdFrame, profile: E2EProfile = ...) -> bytes:
    ...
@typing.overload
def encode(frame: ReferenceFrame, profile: E2EProfile = ...) -> bytes:
    ...
@typing.overload
def encode(frame: StatusFrame, profile: E2EProfile = ...) -> bytes:
    ...
@typing.overload
def encode(frame: LoadEstimateFrame, profile: E2EProfile = ...) -> bytes:
    ...
@typing.overload
def encode(frame: SupervisorFrame, profile: E2EProfile = ...) -> bytes:
    ...
def escalation_bits() -> dict:
    """
    SUP_Escalation bit numbers by name
    """
def fault_bits() -> dict:
    """
    STS_FaultCode bit numbers by name
    """
def frames() -> list:
    """
    the codec's frame constants; secoc_auth: a SecOC authentication frame (sent only with a key)
    """
def layout() -> list:
    """
    the codec's signal constants, one dict per signal (DBC units), the SecOC authentication frames' last
    """
def next_counter(counter: typing.SupportsInt | typing.SupportsIndex) -> int:
    ...
COUNTER_INVALID: int = 15
COUNTER_MAX: int = 14
CRC_INIT: int = 255
CRC_POLY: int = 29
CRC_XOR_OUT: int = 255
LOAD_ESTIMATE_ID: int = 385
REFERENCE_ID: int = 272
SENSOR_ID: int = 256
STATUS_ID: int = 384
SUPERVISOR_ID: int = 386
VALVE_CMD_ID: int = 257
