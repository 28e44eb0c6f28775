"""ROS parameters of the glider nodes: declared from the model's dataclasses, read once.

Every node gets the same files (``--params-file <vehicle>.yaml --params-file <scenario>.yaml``,
docs/CONTRACT.md) and declares every key of every section (``vehicle.m``, ``timing.substeps``
...) with a descriptor built from the field's metadata (description, unit, range), so one
vehicle parameter set serves all nodes.  rclpy ignores keys nobody declares, so the overrides
are compared with the declared names and any extra key refuses the start, as does a missing
key, a wrong type (``1`` for a double) or a value the model's checks reject.  A refusal is one
line on stderr naming the parameter and why, and exit status 2 (:func:`run_node`).

Also here, shared by the three nodes: :class:`GliderNode` (the common start of their
construction) and :class:`TimerStats` (timer jitter on wall time).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import signal
import sys
import tempfile
import time
import typing
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any, NoReturn

import rclpy
import yaml
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.utilities import remove_ros_args

from glider_ros.isolation import PROFILES_ENV, default_profile
from glider_ros.model.description import ModelDescription, describe
from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, yaml_error_text
from glider_ros.model.scenario import (
    OPTIONAL_SECTIONS,
    SECTIONS,
    Scenario,
    scenario_from_parameters,
)
from glider_ros.ros.diagnostics import NodeDiagnostics
from glider_ros.ros.inputs import Refusals, guarded_subscription
from glider_ros.ros.shutdown import destroy_nodes, exit_process
from glider_ros.ros.timing import Timeouts

RCLError = _rclpy.RCLError

#: parameters rclpy itself declares
_BUILTIN = frozenset({'use_sim_time', 'start_type_description_service'})

_TYPES = {
    float: Parameter.Type.DOUBLE,
    int: Parameter.Type.INTEGER,
    bool: Parameter.Type.BOOL,
    str: Parameter.Type.STRING,
}
_TYPE_WORDS = {
    Parameter.Type.DOUBLE: 'a double (write 1.0, not 1)',
    Parameter.Type.INTEGER: 'an integer',
    Parameter.Type.BOOL: 'true or false',
    Parameter.Type.STRING: 'a string',
    Parameter.Type.DOUBLE_ARRAY: 'a list of doubles (write [1.0, 0.0], not [1, 0])',
}


@dataclasses.dataclass(frozen=True)
class NodeParam:
    """A node's own parameter (not from the model's sections).

    ``low``/``high`` give a FloatingPointRange or IntegerRange (inclusive) when set;
    ``low_open`` excludes ``low`` itself (a speed limit of 0 would call any state diverged).
    """

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = True
    low_open: bool = False

    def range_text(self) -> str:
        """The allowed values, as the refusal names them: ``(0, 1000]``, ``>= 0.01``."""
        return _range_text(self.low, self.high, self.low_open)


def _range_text(low: float | None, high: float | None, low_open: bool = False) -> str:
    if low is None and high is None:
        return 'any finite value'
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f'<= {high:g}'
    return f"{'(' if low_open else '['}{low:g}, {high:g}]"


def _ros_type(annotation: Any) -> tuple[Parameter.Type, bool]:
    """ROS parameter type of a dataclass field annotation, and whether it may be None."""
    if annotation in _TYPES:
        return _TYPES[annotation], False
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is tuple and all(a in (float, Ellipsis) for a in args):
        return Parameter.Type.DOUBLE_ARRAY, False
    if type(None) in args:
        inner = [a for a in args if a is not type(None)]
        return _ros_type(inner[0])[0], True
    raise TypeError(f'no ROS parameter type for {annotation!r}')


def _descriptor(name: str, ptype: Parameter.Type, description: str, read_only: bool,
                low: float | None = None, high: float | None = None) -> ParameterDescriptor:
    desc = ParameterDescriptor(name=name, type=ptype.value, description=description,
                               read_only=read_only)
    if low is not None or high is not None:
        if ptype == Parameter.Type.INTEGER:
            desc.integer_range = [IntegerRange(from_value=int(low if low is not None else
                                                              -2**62),
                                               to_value=int(high if high is not None else
                                                            2**62), step=0)]
        elif ptype in (Parameter.Type.DOUBLE, Parameter.Type.DOUBLE_ARRAY):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(-math.inf if low is None else low),
                to_value=float(math.inf if high is None else high), step=0.0)]
    return desc


def _declare(node: Node, name: str, ptype: Parameter.Type, desc: ParameterDescriptor,
             default: Any = None, allowed: str | None = None) -> Any:
    """Declare one parameter and return its value (None: not given and no default);
    ``allowed`` names the range in a refusal (default: the descriptor's)."""
    try:
        if default is None:
            param = node.declare_parameter(name, ptype, desc)
        else:
            param = node.declare_parameter(name, default, desc)
    except ParameterException as exc:
        given = node._parameter_overrides.get(name)  # the overrides rclpy read
        if given is not None and given.type_ != ptype:
            raise GliderConfigError(
                f'parameter {name}: expected {_TYPE_WORDS.get(ptype, ptype.name)}, got '
                f'{given.type_.name.lower()} {given.value!r}') from None
        if given is not None and isinstance(exc, InvalidParameterValueException):
            allowed = allowed or _descriptor_range(desc)
            raise GliderConfigError(f'parameter {name}: {given.value!r} is outside {allowed} '
                                    f'({desc.description})') from None
        raise GliderConfigError(f'parameter {name}: {exc}') from None
    if param.type_ == Parameter.Type.NOT_SET:
        return None
    value = param.value
    return list(value) if ptype == Parameter.Type.DOUBLE_ARRAY else value


def _descriptor_range(desc: ParameterDescriptor) -> str:
    """The range of a descriptor as :func:`_range_text` writes it (unbounded ends left out)."""
    ranges = desc.floating_point_range or desc.integer_range
    if not ranges:
        return 'the allowed range'
    low, high = ranges[0].from_value, ranges[0].to_value
    return _range_text(None if low <= -2**62 else low, None if high >= 2**62 else high)


def declare_scenario(node: Node) -> Scenario:
    """Declare every key of every config section and read them into a :class:`Scenario`.

    Raises
    ------
    GliderConfigError
        Missing or unknown key, wrong type, or a value the model refuses; the message names
        the parameter.
    """
    src = f'node {node.get_fully_qualified_name()} parameters'
    if not any(name.partition('.')[0] in SECTIONS for name in node._parameter_overrides):
        raise GliderConfigError(
            'no scenario parameters: give the vehicle and scenario files (--ros-args '
            '--params-file config/<vehicle>.yaml --params-file config/scenarios/<name>.yaml)')
    # the model's rule first, on the values as given: the same function (types, ranges,
    # target) that checks a file headless, so both accept and refuse the same files
    given: dict[str, dict[str, Any]] = {}
    for name, override in node._parameter_overrides.items():  # private: module docstring
        section, _, key = name.partition('.')
        if key and section in SECTIONS:
            value = override.value
            is_list = not isinstance(value, (str, bytes)) and hasattr(value, '__len__')
            given.setdefault(section, {})[key] = list(value) if is_list else value
    _from_parameters(given, src)
    overrides = set(node._parameter_overrides)
    sections: dict[str, dict[str, Any]] = {}
    for section, cls in SECTIONS.items():
        present = any(k.startswith(section + '.') for k in overrides)
        if section in OPTIONAL_SECTIONS and not present:
            continue
        hints = typing.get_type_hints(cls)
        values: dict[str, Any] = {}
        for fld in dataclasses.fields(cls):
            name = f'{section}.{fld.name}'
            ptype, optional = _ros_type(hints[fld.name])
            meta = fld.metadata
            check = meta.get('check')
            low = 0.0 if check in (POSITIVE, NON_NEGATIVE) else None
            text = f"{meta.get('description', fld.name)} [{meta.get('unit', '-')}]"
            if check == POSITIVE:
                text += ' (> 0)'
            desc = _descriptor(name, ptype, text, True, low)
            has_default = fld.default is not dataclasses.MISSING
            default = None
            if has_default and fld.default not in (None, ()):  # () would declare a byte array
                default = list(fld.default) if isinstance(fld.default, tuple) else fld.default
            if name not in overrides and (optional or not has_default):
                if not optional:
                    raise GliderConfigError(
                        f'parameter {name}: missing ({text}); give it in a --params-file')
                continue
            value = _declare(node, name, ptype, desc, default)
            if value is not None:
                values[fld.name] = value
        sections[section] = values
    return _from_parameters(sections, src)


def _from_parameters(sections: dict[str, dict[str, Any]], src: str) -> Scenario:
    """:func:`scenario_from_parameters`, its message naming the parameter."""
    try:
        return scenario_from_parameters(sections, src)
    except GliderConfigError as exc:
        text = str(exc).removeprefix(f'{src}: ')
        named = text.partition(':')[0].partition('.')[0] in SECTIONS  # section.key: why
        raise GliderConfigError(('parameter ' if named else 'parameters: ') + text) from None


def declare_node_parameters(node: Node, params: Sequence[NodeParam]) -> dict[str, Any]:
    """Declare a node's own parameters (with descriptors) and return their values by name.

    Call it after :func:`declare_scenario`: it ends with :func:`check_unknown`, refusing any
    override neither declared.
    """
    out: dict[str, Any] = {}
    for p in params:
        ptype = Parameter.Type.from_parameter_value(p.default)
        desc = _descriptor(p.name, ptype, p.description, p.read_only, p.low, p.high)
        value = _declare(node, p.name, ptype, desc, p.default, p.range_text())
        if isinstance(value, float) and not math.isfinite(value):
            raise GliderConfigError(f'parameter {p.name}: must be finite, got {value}, allowed '
                                    f'{p.range_text()} ({p.description})')
        if ((p.low is not None and (value < p.low or (p.low_open and value == p.low)))
                or (p.high is not None and value > p.high)):
            raise GliderConfigError(f'parameter {p.name}: {value!r} is outside '
                                    f'{p.range_text()} ({p.description})')
        out[p.name] = value
    check_unknown(node)
    return out


def check_unknown(node: Node) -> None:
    """Refuse overrides that no declaration took (rclpy would silently ignore them), and a
    ``-p`` value rcl dropped for a parameter a file sets (a string for a number: the node
    ran on the file's value)."""
    declared = set(node._parameters)  # names declared on this node
    unknown = sorted(set(node._parameter_overrides) - declared - _BUILTIN)
    if unknown:
        raise GliderConfigError(f'parameter {unknown[0]}: unknown key (no such parameter of '
                                f'{node.get_name()}; check its spelling and section)')
    for name, text in command_line_params(_CLI_ARGS):
        taken = node._parameter_overrides.get(name)
        if taken is None or name not in declared:
            continue
        given = _yaml_value(text)
        if type(given) is not type(taken.value) and not (
                isinstance(given, list) and isinstance(taken.value, (list, tuple))):
            raise GliderConfigError(
                f'parameter {name}: expected {_TYPE_WORDS.get(taken.type_, taken.type_.name)},'
                f' got {type(given).__name__} {given!r} (-p {name}:={text})')


#: the command line rclpy was initialised with (:func:`init_ros`)
_CLI_ARGS: list[str] = []


def _ros_args_values(args: Sequence[str], flags: tuple[str, ...]) -> Iterator[str]:
    """The value after each of ``flags`` in the ``--ros-args`` sections of a command line."""
    ros = False
    for k, arg in enumerate(args):
        if arg == '--ros-args':
            ros = True
        elif arg == '--':
            ros = False
        elif ros and arg in flags and k + 1 < len(args):
            yield args[k + 1]


def command_line_params(args: Sequence[str]) -> list[tuple[str, str]]:
    """(name, value text) of each ``-p name:=value`` / ``--param`` of the ``--ros-args``
    sections of a command line."""
    out = []
    for value in _ros_args_values(args, ('-p', '--param')):
        name, sep, text = value.partition(':=')
        if sep:
            out.append((name, text))
    return out


def _yaml_value(text: str) -> Any:
    """A ``-p`` value as rcl reads it (YAML); text that is no YAML stays a string."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def params_files(args: Sequence[str]) -> list[str]:
    """The ``--params-file`` paths of the ``--ros-args`` sections of a command line."""
    return list(_ros_args_values(args, ('--params-file',)))


def check_params_file(path: str) -> None:
    """Refuse (GliderConfigError, one line) a ``--params-file`` that rcl would fail on with
    a multi-line RCLError: missing, not a file, not UTF-8, not YAML, not a mapping."""
    where = f'--params-file {path}'
    try:
        text = Path(path).read_text(encoding='utf-8')
    except IsADirectoryError:
        raise GliderConfigError(f'{where}: is a directory, not a parameter file') from None
    except FileNotFoundError:
        raise GliderConfigError(f'{where}: no such file') from None
    except OSError as exc:
        raise GliderConfigError(f'{where}: cannot read: {exc.strerror or exc}') from None
    except UnicodeDecodeError:
        raise GliderConfigError(f'{where}: not a text (UTF-8) file') from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise GliderConfigError(f'{where}: {yaml_error_text(exc)}') from None
    if not isinstance(doc, dict):
        raise GliderConfigError(f'{where}: not a ROS 2 parameter file (expected a mapping '
                                "of node names, e.g. '/**', to 'ros__parameters')")


@contextlib.contextmanager
def _stderr_to(sink: IO[bytes]) -> Iterator[None]:
    """Send file descriptor 2 to ``sink`` (rcl logs its own line before an RCLError)."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        os.dup2(sink.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _quiet_rcl(call: Callable[[], Any]) -> Any:
    """Run an rcl call with its own log lines kept off stderr; an RCLError becomes one
    GliderConfigError line."""
    with tempfile.TemporaryFile() as sink:
        try:
            with _stderr_to(sink):
                result = call()
        except RCLError as exc:
            text = str(exc).split(', at ')[0]
            for prefix in ('failed to initialize rcl: ', 'Failed to parse ROS arguments: '):
                text = text.removeprefix(prefix)
            raise GliderConfigError(f'bad ROS arguments: {text}') from None
        sink.seek(0)
        sys.stderr.write(sink.read().decode(errors='replace'))
    return result


def non_ros_args(args: Sequence[str]) -> list[str]:
    """``rclpy.utilities.remove_ros_args(args)``, bad ROS arguments refused as for
    :func:`init_ros`."""
    for path in params_files(args):
        check_params_file(path)
    return _quiet_rcl(lambda: remove_ros_args(list(args)))


def init_ros(args: Sequence[str], **kwargs: Any) -> None:
    """``rclpy.init(args=args, **kwargs)`` with bad command-line ROS arguments refused as
    one :class:`GliderConfigError` line: the ``--params-file`` checks above, then whatever
    rcl still refuses (its own log lines kept off stderr). A process whose environment names
    no Fast DDS profile loads ``config/fastdds_shm.xml``
    (:func:`glider_ros.isolation.default_profile`)."""
    for path in params_files(args):
        check_params_file(path)
    profile = default_profile(os.environ)  # no Fast DDS profile named: config/fastdds_shm.xml
    if profile is not None:
        os.environ[PROFILES_ENV] = str(profile)
    _quiet_rcl(lambda: rclpy.init(args=list(args), **kwargs))
    _CLI_ARGS[:] = args


#: s a stopping node waits at most for its subscribers to acknowledge what it published
DELIVERY_TIMEOUT = 2.0


def deliver_published(nodes: Sequence[Node], timeout: float = DELIVERY_TIMEOUT) -> list[str]:
    """Wait (at most ``timeout`` s in all) until every matched reader of each reliable
    publisher of ``nodes`` has acknowledged its samples; return the topics still unacknowledged.

    A writer destroyed with samples in flight takes them with it: the recorder, which takes
    the graph's last messages after the other nodes stopped, would lose the end of a mission
    on a loaded machine.
    """
    deadline = time.monotonic() + timeout
    late = []
    for node in nodes:
        for pub in node.publishers:
            if pub.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
                continue
            left = max(deadline - time.monotonic(), 0.0)
            with contextlib.suppress(RuntimeError):  # RCLError, InvalidHandle: gone
                if pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                    continue
            late.append(pub.topic_name)
    return late


def run_node(factory: Callable[[], Node], prog: str, args: list[str] | None = None) -> NoReturn:
    """The Jazzy main() idiom for one node: :func:`run_nodes` with ``[factory]``."""
    run_nodes([factory], prog, args)


def run_nodes(factories: Sequence[Callable[[], Node]], prog: str,
              args: list[str] | None = None) -> NoReturn:
    """:func:`spin_nodes`, then the process ends with its exit status
    (:func:`~glider_ros.ros.shutdown.exit_process`):
    the main() of a node executable."""
    exit_process(spin_nodes(factories, prog, args))


def spin_nodes(factories: Sequence[Callable[[], Node]], prog: str,
               args: list[str] | None = None) -> int:
    """The Jazzy main() idiom (init, spin, destroy, shutdown), refusing bad parameters in one line.

    Builds the nodes with ``factories`` after ``rclpy.init``; a :class:`GliderConfigError`
    during construction prints ``<prog>: <why>`` on stderr and returns 2, and so does a node
    that sets ``exit_reason`` while it runs (after the clean-up of all).  The nodes spin on one
    events executor (rclpy.experimental) until SIGINT / SIGTERM / external shutdown, then
    clean up and return 0.  The first signal only sets a flag and later ones are ignored:
    ``ros2 launch`` forwards Ctrl-C to nodes that already got it from the terminal, and a
    second KeyboardInterrupt inside the clean-up would cut it short with a traceback.
    """
    try:
        init_ros(sys.argv if args is None else args,
                 signal_handler_options=SignalHandlerOptions.NO)
    except GliderConfigError as exc:
        print(f'{prog}: refusing to start: {exc}', file=sys.stderr)
        return 2
    stop: list[int] = []

    def on_signal(signum: int, _frame: object) -> None:
        stop.append(signum)
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    nodes: list[Node] = []
    try:
        for factory in factories:
            nodes.append(factory())
    except GliderConfigError as exc:
        print(f'{prog}: refusing to start: {exc}', file=sys.stderr)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)

    def reason() -> str | None:
        return next((r for n in nodes if (r := getattr(n, 'exit_reason', None))), None)

    profile = _profiler(prog)
    try:
        # spin_once in a loop, not spin(): rclpy 7.1's EventsExecutor.spin() ignores signals
        # and polls its timers at ~12 % CPU; this loop sees the flag and idles
        while rclpy.ok() and not stop and reason() is None:
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    finally:
        if profile is not None:
            profile()
        for node in nodes:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
        executor.shutdown()
        late = deliver_published(nodes)
        if late and nodes:
            nodes[0].get_logger().info(f'stopping after {DELIVERY_TIMEOUT:g} s without every '
                                       'subscriber\'s acknowledgement of '
                                       + ', '.join(sorted(set(late))))
        destroy_nodes(nodes)
        rclpy.try_shutdown()
    why = reason()
    if why is not None:
        print(f'{prog}: {why}', file=sys.stderr)
        return 2
    return 0


#: environment variable naming a directory: every node process profiles its spin loop
#: (cProfile) and writes ``<prog>-<pid>.prof`` there when it stops (bench/bench_graph.py
#: ``--profile``; read with ``python -m pstats``)
PROFILE_ENV = 'GLIDER_PROFILE'


def _profiler(prog: str) -> Callable[[], None] | None:
    """Start a cProfile of this process when ``$GLIDER_PROFILE`` is set; return what stops it
    and writes the file (None: not profiling)."""
    out = os.environ.get(PROFILE_ENV)
    if not out:
        return None
    import cProfile

    prof = cProfile.Profile()
    prof.enable()

    def done() -> None:
        prof.disable()
        prof.dump_stats(str(Path(out) / f'{prog}-{os.getpid()}.prof'))
    return done


#: every node declares every timeout of the graph (glider_ros.ros.timing.Timeouts)
TIMEOUT_PARAMS = tuple(
    NodeParam(f.name, f.default, f"{f.metadata['doc']} [{f.metadata['unit']}]",
              f.metadata['low'], f.metadata['high'])
    for f in dataclasses.fields(Timeouts))


#: monotonic s of the first GliderNode of each context (id): its participant's creation
_PARTICIPANT_SINCE: dict[int, float] = {}


class GliderNode(Node):
    """A glider node in namespace ``/glider``: scenario and own parameters declared and read.

    Parameters
    ----------
    name
        Node name.
    params
        The node's own parameters; the first is ``lockstep`` (bool).

    Attributes: ``sc`` (:class:`Scenario`), ``params`` (own values and the timeouts by
    name), ``timeouts`` (:class:`~glider_ros.ros.timing.Timeouts`, ordering checked), ``lockstep``,
    ``model`` (the :class:`~glider_ros.model.description.ModelDescription` of the scenario's
    model: what the node asks instead of branching on its name), ``period`` (control
    period, s), ``period_ns``, ``every`` (control periods per guidance period) and ``stats``
    (a :class:`TimerStats` of the node's fixed-rate timer, or None) and ``diagnostics`` (its
    /diagnostics reports, :mod:`glider_ros.ros.diagnostics`).
    """

    #: ``use_sim_time`` unless the command line sets it: the graph runs on the simulator's
    #: ``/clock`` (the simulator itself, its source, sets False)
    SIM_TIME_DEFAULT = True

    def __init__(self, name: str, params: Sequence[NodeParam]) -> None:
        super().__init__(name, namespace='/glider')
        #: monotonic s since when this process's DDS participant exists (made with the first
        #: node of the context: nodes composed in one process share it): discovery runs from here
        self.created = _PARTICIPANT_SINCE.setdefault(id(self.context), time.monotonic())
        if 'use_sim_time' not in self._parameter_overrides and self.SIM_TIME_DEFAULT:
            self.set_parameters([Parameter('use_sim_time', value=True)])
        #: set by a node that must stop (one line, exit status 2; see run_node)
        self.exit_reason: str | None = None
        self.sc = declare_scenario(self)
        self.sc.navigation.check_graph(self.sc.sensors, self.sc.timing.control_period,
                                       self.sc.datum is not None)
        self.params = declare_node_parameters(self, [*params, *TIMEOUT_PARAMS])
        self.timeouts = Timeouts(**{p.name: self.params[p.name] for p in TIMEOUT_PARAMS})
        self.timeouts.check()
        self.lockstep: bool = self.params['lockstep']
        self.model: ModelDescription = describe(self.sc.info.model)
        self.period = self.sc.timing.control_period
        self.period_ns = round(self.period * 1e9)
        self.every = self.sc.timing.guidance_every
        self.stats: TimerStats | None = None
        self.refusals = Refusals(self)
        self.diagnostics = NodeDiagnostics(self, self.refusals.count, lambda: self.stats)

    def subscribe(self, msg_type: Any, topic: str, callback: Callable[[Any], None],
                  qos_profile: QoSProfile, *, raw: bool = False,
                  one_source: bool = True) -> Subscription:
        """A subscription whose callback survives any message (:mod:`glider_ros.ros.inputs`);
        its arrivals are reported on /diagnostics (:mod:`glider_ros.ros.diagnostics`)."""
        seen = self.diagnostics.inputs.track(topic, graph=one_source)

        def tracked(msg: Any) -> None:
            seen()
            callback(msg)
        return guarded_subscription(self, self.refusals, msg_type, topic, tracked,
                                    qos_profile, raw=raw, one_source=one_source)

    def close(self) -> None:
        """Publish the last /diagnostics report (timer statistics since start included)."""
        self.diagnostics.publish()


class TimerStats:
    """Wall-clock (monotonic) intervals between a timer's callbacks, for the jitter report.

    ``what`` names the timer in the report (``step timer``, ``control timer`` ...).
    """

    def __init__(self, what: str) -> None:
        self.what = what
        self._last: float | None = None
        self._n = 0
        self._sum = 0.0
        self._sum2 = 0.0
        self._min = math.inf
        self._max = 0.0

    def tick(self) -> None:
        """Record one callback."""
        now = time.monotonic()
        if self._last is not None:
            dt = now - self._last
            self._n += 1
            self._sum += dt
            self._sum2 += dt * dt
            self._min = min(self._min, dt)
            self._max = max(self._max, dt)
        self._last = now

    def summary(self) -> tuple[int, float, float, float, float]:
        """(n, mean, std, min, max) of the intervals so far (wall s; zeros before two ticks)."""
        if self._n == 0:
            return 0, 0.0, 0.0, 0.0, 0.0
        mean = self._sum / self._n
        std = math.sqrt(max(self._sum2 / self._n - mean * mean, 0.0))
        return self._n, mean, std, self._min, self._max
