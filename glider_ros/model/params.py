"""Vehicle parameters and the validated reading of ROS 2 parameter files.

The vehicle sets live in ``config/*.yaml`` as ROS 2 parameter files (``/**: ros__parameters:``),
so the nodes load the very same files with ``--params-file``. This module reads such files,
merges them (a scenario file overrides the vehicle file) and turns a section into a frozen
dataclass, checking every key. The helpers are generic: ``control.py``, ``guidance.py`` and
``scenario.py`` build their own dataclasses with them.

Fields declare their unit and constraint with :func:`param`; the metadata (``unit``,
``description``, ``check``) is what :func:`section_to_dataclass` validates and what a node can
use for its parameter descriptors.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import re
import types
import typing
from collections.abc import Mapping
from functools import cache, cached_property
from pathlib import Path
from typing import Any, TypeVar

import yaml

__all__ = [
    "GliderConfigError",
    "Vehicle",
    "load_vehicle",
    "merge_parameter_files",
    "merge_sections",
    "param",
    "read_parameter_file",
    "section_to_dataclass",
    "vehicle_from_parameters",
]

T = TypeVar("T")

POSITIVE = "positive"
NON_NEGATIVE = "non-negative"


class GliderConfigError(ValueError):
    """A configuration (file, key or request) the model cannot use; the message says why."""


def read_text_file(path: Path) -> str:
    """The UTF-8 text of ``path``, or GliderConfigError in one line (unreadable, not text)."""
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise GliderConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise GliderConfigError(f"{path}: not a text (UTF-8) file") from None


def yaml_error_text(exc: yaml.YAMLError) -> str:
    """One line for a YAML syntax error: where (line, column) and what."""
    mark = getattr(exc, "problem_mark", None)
    at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    problem = getattr(exc, "problem", None) or str(exc).strip().splitlines()[0]
    return f"YAML syntax error{at}: {problem}"


def param(
    unit: str,
    description: str,
    *,
    check: str | None = None,
    default: Any = dataclasses.MISSING,
) -> Any:
    """Declare a dataclass field with its unit, description and an optional sign check.

    Parameters
    ----------
    unit : str
        SI unit of the value (``"-"`` for dimensionless, ``"rad"``, ``"kg"`` ...).
    description : str
        One line for humans and ROS parameter descriptors.
    check : {None, "positive", "non-negative"}
        Constraint enforced by :func:`section_to_dataclass`.
    default : optional
        Default value; without it the key is required in the file.
    """
    if check not in (None, POSITIVE, NON_NEGATIVE):
        raise ValueError(f"unknown check {check!r}")
    meta = {"unit": unit, "description": description, "check": check}
    return dataclasses.field(default=default, metadata=meta)


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """Simplified glider of thesis §2.1 (m_w at the CB, ballast m_b at the CB, r_b = 0).

    All values SI. Hydrodynamic coefficients as in thesis eqs. 2.23–2.28 (kg/m per rad^k
    times V² gives N; moments N m). Masses m1..m3 of eq. 2.17 are properties.
    """

    m: float = param("kg", "mass of the displaced fluid", check=POSITIVE)
    m_h: float = param("kg", "hull mass, uniformly distributed (thesis 2.1)", check=POSITIVE)
    m_bar: float = param("kg", "movable point mass m-bar", check=POSITIVE)
    m_f1: float = param("kg", "added mass, body axis 1 (eq. 2.15)", check=POSITIVE)
    m_f2: float = param("kg", "added mass, body axis 2 (eq. 2.15)", check=POSITIVE)
    m_f3: float = param("kg", "added mass, body axis 3 (eq. 2.15)", check=POSITIVE)
    J1: float = param("kg m^2", "inertia J_h + J_f, body axis 1 (eq. 2.18)", check=POSITIVE)
    J2: float = param("kg m^2", "inertia J_h + J_f, body axis 2 (eq. 2.18)", check=POSITIVE)
    J3: float = param("kg m^2", "inertia J_h + J_f, body axis 3 (eq. 2.18)", check=POSITIVE)
    K_D0: float = param("kg/m", "drag coefficient, D = (K_D0 + K_D a^2) V^2 (eq. 2.23)",
                        check=NON_NEGATIVE)
    K_D: float = param("kg/m/rad^2", "drag coefficient in alpha^2 (eq. 2.23)", check=POSITIVE)
    K_L0: float = param("kg/m", "lift coefficient, L = (K_L0 + K_L a) V^2 (eq. 2.25)")
    K_L: float = param("kg/m/rad", "lift coefficient in alpha (eq. 2.25; > 0: eqs. 3.8-3.10 "
                       "divide by it)", check=POSITIVE)
    K_beta: float = param("kg/m/rad", "side-force coefficient, SF = -K_beta b V^2 (eq. 2.24)")
    K_M0: float = param("kg", "pitch moment coefficient (eq. 2.27)")
    K_M: float = param("kg/rad", "pitch moment coefficient in alpha (eq. 2.27)")
    K_MY: float = param("kg/rad", "yaw moment coefficient in beta (eq. 2.28)")
    K_MR: float = param("kg/rad", "roll moment coefficient in beta (eq. 2.26)")
    K_q1: float = param("kg s/rad", "roll-rate damping, K_q1 Omega1 V^2 (eq. 2.26)")
    K_q2: float = param("kg s/rad", "pitch-rate damping, K_q2 Omega2 V^2 (eq. 2.27)")
    K_q3: float = param("kg s/rad", "yaw-rate damping, K_q3 Omega3 V^2 (eq. 2.28)")
    m_w: float = param(
        "kg", "fixed point mass at the CB (thesis sets 0)", check=NON_NEGATIVE, default=0.0
    )
    g: float = param("m/s^2", "gravitational acceleration", check=POSITIVE, default=9.81)

    @property
    def m_s(self) -> float:
        """Stationary body mass in M (kg): m_h + m_w; m_w = 0 gives thesis eq. 2.13."""
        return self.m_h + self.m_w

    @property
    def m1(self) -> float:
        """Diagonal of M = m_h I + M_f, axis 1 (kg), thesis eqs. 2.13/2.17."""
        return self.m_s + self.m_f1

    @property
    def m2(self) -> float:
        """Diagonal of M, axis 2 (kg), thesis eqs. 2.13/2.17."""
        return self.m_s + self.m_f2

    @property
    def m3(self) -> float:
        """Diagonal of M, axis 3 (kg), thesis eqs. 2.13/2.17."""
        return self.m_s + self.m_f3

    @property
    def m_fixed(self) -> float:
        """Vehicle mass without ballast, m_h + m_w + m-bar (kg)."""
        return self.m_h + self.m_w + self.m_bar

    @property
    def m_b_neutral(self) -> float:
        """Ballast for neutral buoyancy m_0 = 0 (kg), from thesis eq. 2.1."""
        return self.m - self.m_fixed

    def excess_mass(self, m_b: float) -> float:
        """Net buoyancy m_0 = m_h + m_w + m_b + m-bar - m (kg), thesis eqs. 2.1/2.2."""
        return self.m_fixed + m_b - self.m

    @cached_property
    def coeffs(self) -> tuple[float, ...]:
        """Constants of the scalar right-hand sides, in the order ``dynamics`` unpacks them."""
        return (
            self.m1, self.m2, self.m3, self.J1, self.J2, self.J3, self.m_bar,
            self.m_fixed - self.m, self.g,
            self.K_D0, self.K_D, self.K_L0, self.K_L, self.K_beta,
            self.K_M0, self.K_M, self.K_MY, self.K_MR, self.K_q1, self.K_q2, self.K_q3,
        )  # fmt: skip

    @cached_property
    def accel_gain_consts(self) -> tuple[float, ...]:
        """(1/m̄ + 1/m1, 1/m̄ + 1/m2, 1/m̄ + 1/m3, 1/J1, 1/J2, 1/J3) in 1/kg and 1/(kg m²):
        the constants of the gain F of r̈_P = Z + F u (thesis eq. 3.22)."""
        ib = 1.0 / self.m_bar
        return (ib + 1.0 / self.m1, ib + 1.0 / self.m2, ib + 1.0 / self.m3,
                1.0 / self.J1, 1.0 / self.J2, 1.0 / self.J3)


# --------------------------------------------------------------------------- files


class RosParameterLoader(yaml.SafeLoader):
    """YAML loader that types plain scalars as ROS 2's parameter-file parser (rcl_yaml_param_
    parser) does, so a file means the same headless and to the nodes: the rcl words for true
    and false (``y``, ``yes``, ``on`` ...), an integer if ``strtol`` reads all of it (``010`` is
    octal, ``0x10`` hex), else a double if ``strtod`` does (``1.0e12`` and ``1e12`` are
    doubles, which YAML 1.1 reads as strings; ``.inf``, ``nan``), else a string (``null``
    too). Quoted scalars and mapping keys stay strings."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """A mapping whose plain scalar keys are strings (``n:`` is a name, not false)."""
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key_node.tag = "tag:yaml.org,2002:str"
        return super().construct_mapping(node, deep)


RosParameterLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag.rsplit(":", 1)[-1] not in
            ("bool", "int", "float", "null", "timestamp")]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_RCL_TRUE = ("y", "Y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON")
_RCL_FALSE = ("n", "N", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF")
for _tag, _rx in (
    ("bool", "|".join(_RCL_TRUE + _RCL_FALSE)),
    ("int", r"[-+]?(?:0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)"),
    ("float", r"[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
              r"|\.(?:inf|Inf|INF|nan|NaN|NAN)|(?i:inf|infinity|nan))"),
):
    RosParameterLoader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}",
                                             re.compile(f"^(?:{_rx})$"), None)
RosParameterLoader.add_constructor(
    "tag:yaml.org,2002:bool",
    lambda loader, node: loader.construct_scalar(node) in _RCL_TRUE)


def read_parameter_file(path: str | Path) -> dict[str, Any]:
    """Read a ROS 2 parameter file and return its ``ros__parameters`` mapping.

    The top key is ``/**`` or a node name (one top key only).

    Raises
    ------
    GliderConfigError
        File missing, not YAML, or not in the parameter-file layout.
    """
    path = Path(path)
    text = read_text_file(path)
    try:
        doc = yaml.load(text, Loader=RosParameterLoader)
    except yaml.YAMLError as exc:
        raise GliderConfigError(f"{path}: {yaml_error_text(exc)}") from None
    if not isinstance(doc, dict) or len(doc) != 1:
        raise GliderConfigError(
            f"{path}: expected a ROS 2 parameter file with one top-level key "
            "('/**' or a node name) holding 'ros__parameters'"
        )
    (node, body), = doc.items()
    if not isinstance(body, dict) or "ros__parameters" not in body:
        hint = (" (a waypoint mission file: give it with --mission)" if node == "mission"
                else "")
        raise GliderConfigError(f"{path}: top-level key {node!r} has no 'ros__parameters'"
                                + hint)
    extra = set(body) - {"ros__parameters"}
    if extra:
        raise GliderConfigError(
            f"{path}: unexpected keys beside 'ros__parameters': {sorted(extra)}"
        )
    params = body["ros__parameters"]
    if not isinstance(params, dict):
        raise GliderConfigError(f"{path}: 'ros__parameters' must be a mapping")
    return params


def merge_sections(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive merge of nested mappings; values of ``override`` win."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge_sections(out[key], value)
        else:
            out[key] = value
    return out


def merge_parameter_files(*paths: str | Path) -> dict[str, Any]:
    """Read several parameter files and merge them, later files overriding earlier ones.

    This is what ``--params-file a.yaml --params-file b.yaml`` does for a node.
    """
    merged: dict[str, Any] = {}
    for path in paths:
        merged = merge_sections(merged, read_parameter_file(path))
    return merged


# --------------------------------------------------------------------------- validation


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _convert(value: Any, typ: Any, where: str) -> Any:
    """Check ``value`` against the annotation ``typ`` and return it converted."""
    origin = typing.get_origin(typ)
    if typ is Any:  # a nested section its owner validates itself
        return value
    if typ is float:
        if isinstance(value, int) and not isinstance(value, bool):  # as a ROS double parameter
            raise GliderConfigError(f"{where}: expected a double (write 1.0, not 1), got "
                                    f"integer {value!r}")
        if not _is_number(value):
            raise GliderConfigError(f"{where}: expected a number, got {type(value).__name__} "
                                    f"{value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise GliderConfigError(f"{where}: must be finite (got {value})")
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise GliderConfigError(f"{where}: expected an integer, got {type(value).__name__} "
                                    f"{value!r}")
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise GliderConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise GliderConfigError(f"{where}: expected a string, got {value!r}")
        return value
    if isinstance(typ, type) and issubclass(typ, enum.Enum):
        by_name = {member.name.lower(): member for member in typ}
        if isinstance(value, str) and value.lower() in by_name:
            return by_name[value.lower()]
        raise GliderConfigError(f"{where}: expected one of {list(by_name)}, got {value!r}")
    if origin is tuple:
        args = typing.get_args(typ)
        if not isinstance(value, (list, tuple)):
            raise GliderConfigError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            items = [args[0]] * len(value)
        else:
            items = list(args)
            if len(value) != len(items):
                raise GliderConfigError(f"{where}: expected {len(items)} values, "
                                        f"got {len(value)}")
        return tuple(_convert(v, t, f"{where}[{i}]") for i, (v, t) in
                     enumerate(zip(value, items, strict=True)))
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(typ)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, where)
            except GliderConfigError as exc:
                errors.append(str(exc))
        raise GliderConfigError(errors[0] if errors else f"{where}: invalid value {value!r}")
    raise TypeError(f"{where}: unsupported field type {typ!r}")


@cache
def _type_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints`` of a dataclass, evaluated once per class."""
    return typing.get_type_hints(cls)


def section_to_dataclass(cls: type[T], section: Any, file: str | Path, section_name: str) -> T:
    """Validate a parameter section and build the dataclass ``cls`` from it.

    Parameters
    ----------
    cls : dataclass type
        Target; fields declared with :func:`param` get their sign check.
    section : mapping
        The section as read from the file(s).
    file : str or Path
        Named in error messages (the file or files the section came from).
    section_name : str
        Name of the section in the file, e.g. ``"vehicle"``.

    Raises
    ------
    GliderConfigError
        Missing key, unknown key, wrong type, non-finite number or failed sign check; the
        message names the file, the key and the problem.
    """
    if not isinstance(section, Mapping):
        raise GliderConfigError(f"{file}: section '{section_name}' missing or not a mapping")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    hints = _type_hints(cls)
    unknown = sorted(set(section) - set(fields))
    if unknown:
        raise GliderConfigError(
            f"{file}: {section_name}.{unknown[0]}: unknown key (known keys: "
            f"{', '.join(fields)})"
        )
    kwargs: dict[str, Any] = {}
    for name, fld in fields.items():
        where = f"{file}: {section_name}.{name}"
        if name not in section:
            if fld.default is dataclasses.MISSING and fld.default_factory is dataclasses.MISSING:
                unit = fld.metadata.get("unit")
                hint = f" ({fld.metadata['description']}, {unit})" if unit else ""
                raise GliderConfigError(f"{where}: missing required key{hint}")
            continue
        value = _convert(section[name], hints[name], where)
        check = fld.metadata.get("check")
        if check == POSITIVE and not value > 0:
            raise GliderConfigError(f"{where}: must be > 0 (got {value})")
        if check == NON_NEGATIVE and not value >= 0:
            raise GliderConfigError(f"{where}: must be >= 0 (got {value})")
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except GliderConfigError as exc:
        raise GliderConfigError(f"{file}: {section_name}: {exc}") from exc


def vehicle_from_parameters(params: Mapping[str, Any], source: str | Path) -> Vehicle:
    """Build the :class:`Vehicle` from the ``vehicle`` section of merged parameters."""
    return section_to_dataclass(Vehicle, params.get("vehicle"), source, "vehicle")


def load_vehicle(path: str | Path, *overrides: str | Path) -> Vehicle:
    """Load and validate the vehicle of a parameter file (optionally overridden by others).

    Examples
    --------
    >>> veh = load_vehicle("config/rogue_2d.yaml")  # doctest: +SKIP
    """
    paths = (path, *overrides)
    source = " + ".join(str(p) for p in paths)
    return vehicle_from_parameters(merge_parameter_files(*paths), source)
