"""
deploy node logic: ControllerNode, PlantNode, clutchd's config
"""
from __future__ import annotations
import clutchctl._core
import clutchctl._core.can
import typing
__all__: list[str] = ['BusEvent', 'CanIds', 'ControllerNode', 'ControllerNodeConfig', 'ControllerTick', 'FAULT_BITS', 'PlantNode', 'PlantNodeConfig', 'Recovery', 'RxResult', 'SafeState', 'TRIP_FAULTS', 'config_keys', 'load_config', 'parse_config']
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
    def valve_cmd(self) -> int:
        ...
    @valve_cmd.setter
    def valve_cmd(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ControllerNodeConfig:
    """
    controller node configuration, SI units
    """
    controller: clutchctl._core.ControllerParams
    ids: CanIds
    recovery: Recovery
    safe_state: SafeState
    def __init__(self) -> None:
        ...
    def validate(self) -> str:
        ...
    @property
    def e2e_error_limit(self) -> int:
        ...
    @e2e_error_limit.setter
    def e2e_error_limit(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def recovery_frames(self) -> int:
        ...
    @recovery_frames.setter
    def recovery_frames(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_max_delta(self) -> int:
        ...
    @reference_max_delta.setter
    def reference_max_delta(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_timeout(self) -> float:
        """
        [s]
        """
    @reference_timeout.setter
    def reference_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_max_delta(self) -> int:
        ...
    @sensor_max_delta.setter
    def sensor_max_delta(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sensor_timeout(self) -> float:
        """
        [s]
        """
    @sensor_timeout.setter
    def sensor_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stale_hold_ticks(self) -> int:
        """
        [ticks] a missing sample holds the last command this long, then closes
        """
    @stale_hold_ticks.setter
    def stale_hold_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def status_every(self) -> int:
        """
        [ticks]
        """
    @status_every.setter
    def status_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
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
def config_keys() -> list[str]:
    """
    every key of clutchd's configuration file
    """
def load_config(path: str) -> ControllerNodeConfig:
    ...
def parse_config(text: str, filename: str = '<string>') -> ControllerNodeConfig:
    """
    clutchd's TOML configuration -> ControllerNodeConfig; ValueError naming key and line
    """
FAULT_BITS: dict = {'SensorTimeout': 1, 'SensorE2E': 2, 'ReferenceTimeout': 4, 'ReferenceE2E': 8, 'BadPosition': 16, 'BadPressure': 32, 'BadReference': 64, 'Overrun': 128, 'CanErrorPassive': 256, 'CanBusOff': 512, 'TxFailed': 1024, 'PositionRate': 2048, 'PressureRate': 4096, 'PositionStuck': 8192, 'PressureStuck': 16384, 'ModelInconsistent': 32768}
TRIP_FAULTS: int = 65151
