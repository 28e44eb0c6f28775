"""Sweep files (``config/sweeps/*.yaml``, docs/SWEEPS.md): a base scenario, distributions over
its parameters, a sample count and a seed → a reproducible list of runs.

A sweep file::

    sweep:
      scenario: aligned_3d          # a name in config/scenarios/ or a file (relative to here)
      samples: 1000
      seed: 16
      loop: fast                    # fast (compiled twin) or scalar (the reference loop)
    parameters:                     # 'section.key' of the merged scenario parameters
      target.position_ned: {ring: {center: [20.0, 20.0], radius: [300.0, 700.0]}}
      initial.yaw_offset_deg: {uniform: [-20.0, 20.0]}
      vehicle.K_D: {uniform: [0.9, 1.1], relative: true}     # ±10 % on the base value
      vehicle.m: {normal: [0.0, 0.02], within: [-0.05, 0.05], offset: true}  # kg
      current: {speed: {uniform: [0.0, 0.1]}, direction_deg: {uniform: [0.0, 360.0]}}

Distributions of one number: ``uniform: [low, high]``, ``normal: [mean, std]`` (with
``within: [low, high]``: truncated there by redrawing), ``choice: [a, b, ...]``,
``value: a``, ``integers: [low, high]`` (equally likely, both ends included: noise seeds
such as ``sensors.seed``, written as integers); ``relative: true`` multiplies the base value
by the draw, ``offset: true`` adds it. A 3-vector ``*position_ned`` takes
``box: {north: [lo, hi], east: [lo, hi], depth: [lo, hi]}`` (an axis left out keeps the
base value) or ``ring: {center: [n, e], radius: [lo, hi], bearing_deg: [lo, hi]}``
(bearing clockwise from north, default all round, uniform in area). ``current`` draws a
uniform current: ``speed`` (m/s) and ``direction_deg`` (towards, clockwise from north).

Sampling: each parameter draws from its own stream, ``numpy.random.default_rng([seed,
crc32(path)])``, all its samples at once: the same file and seed give the same runs, and
adding a parameter leaves the draws of the others unchanged.

Before any run every parameter is checked (:func:`load_sweep`): its path must name a key of
the scenario's sections, and every extreme of its distribution (bounds, corners, choices) must
give a scenario that validates and a mission that builds, the other parameters at their base
values; otherwise :class:`~glider_ros.model.params.GliderConfigError` names the parameter.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from glider_ros.model.params import (
    GliderConfigError,
    merge_parameter_files,
    read_parameter_file,
    section_to_dataclass,
    yaml_error_text,
)
from glider_ros.model.scenario import (
    SECTIONS,
    Scenario,
    ScenarioInfo,
    scenario_from_parameters,
    scenario_path,
    vehicle_path,
)
from glider_ros.model.simulate import build_mission

__all__ = ["LOOPS", "Parameter", "Sweep", "load_sweep", "scenario_parameters"]

LOOPS = ("fast", "scalar")
_SCALAR_KINDS = ("uniform", "normal", "choice", "value", "integers")
_VECTOR_KINDS = ("box", "ring")
_MAX_REDRAWS = 1000  # truncated normal: give up when the window holds almost no mass


def scenario_parameters(name_or_path: str | Path) -> tuple[dict[str, Any], str, tuple[Path, Path]]:
    """Merged parameters (vehicle file, then scenario file) of a scenario, as
    :func:`~glider_ros.model.scenario.load_scenario` merges them: (merged, source, files)."""
    spath = scenario_path(name_or_path)
    own = read_parameter_file(spath)
    info = section_to_dataclass(ScenarioInfo, own.get("scenario"), spath, "scenario")
    vpath = vehicle_path(info.vehicle_file, spath)
    return merge_parameter_files(vpath, spath), f"{vpath} + {spath}", (vpath, spath)


def _pair(v: Any, what: str) -> tuple[float, float]:
    if (not isinstance(v, list | tuple) or len(v) != 2
            or not all(isinstance(c, int | float) and not isinstance(c, bool) for c in v)):
        raise GliderConfigError(f"{what}: expected [low, high] (two numbers), got {v!r}")
    lo, hi = float(v[0]), float(v[1])
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise GliderConfigError(f"{what}: need finite low <= high, got {v!r}")
    return lo, hi


@dataclass(frozen=True)
class Parameter:
    """One sampled parameter: ``path`` ('section.key', or 'current'), its distribution
    ``spec`` (module docstring) and the columns it adds to the results table."""

    path: str
    spec: Mapping[str, Any]

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names of the drawn values (one per number)."""
        if self.path == "current":
            return ("current.speed", "current.direction_deg")
        if self._vector_kind():
            return tuple(f"{self.path}.{ax}" for ax in ("north", "east", "depth"))
        return (self.path,)

    def _vector_kind(self) -> str | None:
        kinds = [k for k in _VECTOR_KINDS if k in self.spec]
        return kinds[0] if kinds else None

    # ---------------------------------------------------------------- drawing

    def draw(self, n: int, seed: int, base: Any) -> np.ndarray:
        """(n, len(columns)) values: the numbers as they go into the scenario."""
        rng = np.random.default_rng([seed, zlib.crc32(self.path.encode())])
        if self.path == "current":
            speed = _draw_scalar(self.spec["speed"], rng, n, f"{self.path}.speed")
            direc = _draw_scalar(self.spec.get("direction_deg", {"value": 0.0}), rng, n,
                                 f"{self.path}.direction_deg")
            return np.column_stack([speed, direc])
        kind = self._vector_kind()
        if kind == "box":
            box = self.spec["box"]
            cols = []
            for i, ax in enumerate(("north", "east", "depth")):
                if ax in box:
                    lo, hi = _pair(box[ax], f"{self.path}.box.{ax}")
                    cols.append(rng.uniform(lo, hi, n))
                else:
                    cols.append(np.full(n, float(base[i])))
            return np.column_stack(cols)
        if kind == "ring":
            ring = self.spec["ring"]
            cn, ce = _point2(ring.get("center", [base[0], base[1]]), f"{self.path}.ring.center")
            r_lo, r_hi = _pair(ring["radius"], f"{self.path}.ring.radius")
            b_lo, b_hi = _pair(ring.get("bearing_deg", [0.0, 360.0]),
                               f"{self.path}.ring.bearing_deg")
            r = np.sqrt(rng.uniform(r_lo * r_lo, r_hi * r_hi, n))  # uniform in area
            b = np.radians(rng.uniform(b_lo, b_hi, n))
            return np.column_stack([cn + r * np.cos(b), ce + r * np.sin(b),
                                    np.full(n, float(base[2]))])
        v = _draw_scalar(self.spec, rng, n, self.path)
        return self._apply_base(v, base)[:, None]

    def _apply_base(self, v: np.ndarray, base: Any) -> np.ndarray:
        if self.spec.get("relative"):
            return v * float(base)
        if self.spec.get("offset"):
            return v + float(base)
        return v

    def extremes(self, base: Any) -> list[tuple[float, ...]]:
        """The values at the ends of the distribution's support (checked before the runs)."""
        if self.path == "current":
            sp = _support(self.spec["speed"], "current.speed")
            dr = _support(self.spec.get("direction_deg", {"value": 0.0}),
                          "current.direction_deg")
            return [(s, d) for s in sp for d in dr]
        kind = self._vector_kind()
        if kind == "box":
            axes = []
            for i, ax in enumerate(("north", "east", "depth")):
                b = self.spec["box"]
                axes.append(_pair(b[ax], f"{self.path}.box.{ax}") if ax in b
                            else (float(base[i]),))
            return [(a, b, c) for a in axes[0] for b in axes[1] for c in axes[2]]
        if kind == "ring":
            ring = self.spec["ring"]
            cn, ce = _point2(ring.get("center", [base[0], base[1]]), f"{self.path}.ring.center")
            _, r_hi = _pair(ring["radius"], f"{self.path}.ring.radius")
            return [(cn + dn * r_hi, ce + de * r_hi, float(base[2]))
                    for dn, de in ((1, 0), (-1, 0), (0, 1), (0, -1), (0, 0))]
        return [(float(v),) for v in self._apply_base(
            np.array(_support(self.spec, self.path)), base)]

    def check_spec(self, sections: Mapping[str, Any]) -> Any:
        """Check the path and the spec's shape; returns the base value."""
        if self.path == "current":
            if "current" not in SECTIONS:
                raise GliderConfigError("parameters.current: this model has no current: "
                                        "section")
            extra = set(self.spec) - {"speed", "direction_deg"}
            if extra or "speed" not in self.spec:
                raise GliderConfigError("parameters.current: give speed (and direction_deg) "
                                        f"distributions, got keys {sorted(self.spec)}")
            return None
        section, _, key = self.path.partition(".")
        if section not in SECTIONS or section == "scenario":
            raise GliderConfigError(
                f"parameters.{self.path}: unknown parameter path (sections: "
                f"{sorted(s for s in SECTIONS if s != 'scenario')})")
        names = [f.name for f in dataclasses.fields(SECTIONS[section])]
        if key not in names:
            raise GliderConfigError(f"parameters.{self.path}: unknown parameter path "
                                    f"({section} has {names})")
        base = (sections.get(section) or {}).get(key)
        if base is None:
            default = next(f for f in dataclasses.fields(SECTIONS[section]) if f.name == key)
            base = None if default.default is dataclasses.MISSING else default.default
        kind = self._vector_kind()
        if kind:
            if not self.path.endswith("position_ned"):
                raise GliderConfigError(f"parameters.{self.path}: {kind} is for a "
                                        "*position_ned parameter")
            if base is None or len(base) != 3:
                raise GliderConfigError(f"parameters.{self.path}: the scenario has no base "
                                        "position to complete the box or ring")
            return base
        kinds = [k for k in _SCALAR_KINDS if k in self.spec]
        if len(kinds) != 1:
            raise GliderConfigError(f"parameters.{self.path}: give one of "
                                    f"{list(_SCALAR_KINDS + _VECTOR_KINDS)}, got "
                                    f"{sorted(self.spec)}")
        if "integers" in self.spec and self.spec.get("relative"):
            raise GliderConfigError(f"parameters.{self.path}: integers take offset, not "
                                    "relative")
        if (self.spec.get("relative") or self.spec.get("offset")) and not isinstance(
                base, int | float):
            raise GliderConfigError(f"parameters.{self.path}: relative/offset need a numeric "
                                    f"base value, the scenario has {base!r}")
        if isinstance(base, list | tuple):
            raise GliderConfigError(f"parameters.{self.path}: a vector; sample it with box "
                                    "or ring")
        return base

    def apply(self, merged: dict[str, Any], values: tuple[float, ...]) -> None:
        """Write drawn ``values`` into ``merged`` parameters (in place)."""
        if self.path == "current":
            speed, direc = values
            d = math.radians(direc)
            cur = dict(merged.get("current") or {})
            cur.update(kind="uniform", north=speed * math.cos(d), east=speed * math.sin(d))
            merged["current"] = cur
            return
        section, _, key = self.path.partition(".")
        sec = dict(merged.get(section) or {})
        if "integers" in self.spec:
            sec[key] = int(values[0])
        else:
            sec[key] = list(values) if len(values) > 1 else values[0]
        merged[section] = sec


def _support(spec: Mapping[str, Any], what: str) -> list[float]:
    if "uniform" in spec:
        return list(_pair(spec["uniform"], f"{what}.uniform"))
    if "normal" in spec:
        _pair_any(spec["normal"], f"{what}.normal")
        if "within" not in spec:
            raise GliderConfigError(f"parameters.{what}: a normal distribution is unbounded; "
                                    "give within: [low, high]")
        return list(_pair(spec["within"], f"{what}.within"))
    if "choice" in spec:
        c = spec["choice"]
        if not isinstance(c, list) or not c or not all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in c):
            raise GliderConfigError(f"parameters.{what}.choice: a non-empty list of numbers")
        return [float(v) for v in c]
    if "integers" in spec:
        v = spec["integers"]
        if (not isinstance(v, list) or len(v) != 2 or not all(
                isinstance(c, int) and not isinstance(c, bool) for c in v) or v[0] > v[1]):
            raise GliderConfigError(f"parameters.{what}.integers: [low, high], two integers, "
                                    f"low <= high, got {v!r}")
        return [float(v[0]), float(v[1])]
    if "value" in spec:
        v = spec["value"]
        if not isinstance(v, int | float) or isinstance(v, bool):
            raise GliderConfigError(f"parameters.{what}.value: a number, got {v!r}")
        return [float(v)]
    raise GliderConfigError(f"parameters.{what}: give one of {list(_SCALAR_KINDS)}")


def _point2(v: Any, what: str) -> tuple[float, float]:
    if (not isinstance(v, list | tuple) or len(v) != 2
            or not all(isinstance(c, int | float) and math.isfinite(c) for c in v)):
        raise GliderConfigError(f"{what}: expected [north, east] (two numbers), got {v!r}")
    return float(v[0]), float(v[1])


def _pair_any(v: Any, what: str) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise GliderConfigError(f"parameters.{what}: expected [mean, std]")
    mean, std = float(v[0]), float(v[1])
    if not (math.isfinite(mean) and math.isfinite(std)) or std < 0.0:
        raise GliderConfigError(f"parameters.{what}: need a finite mean and std >= 0")
    return mean, std


def _draw_scalar(spec: Mapping[str, Any], rng: np.random.Generator, n: int,
                 what: str) -> np.ndarray:
    if "uniform" in spec:
        lo, hi = _pair(spec["uniform"], what)
        return rng.uniform(lo, hi, n)
    if "normal" in spec:
        mean, std = _pair_any(spec["normal"], what)
        lo, hi = _pair(spec["within"], what)
        out = rng.normal(mean, std, n)
        for _ in range(_MAX_REDRAWS):
            bad = (out < lo) | (out > hi)
            if not bad.any():
                return out
            out[bad] = rng.normal(mean, std, int(bad.sum()))
        raise GliderConfigError(f"parameters.{what}: within: [{lo}, {hi}] holds almost none "
                                "of the normal distribution")
    if "choice" in spec:
        return rng.choice(np.array(_support(spec, what)), n)
    if "integers" in spec:
        lo, hi = _support(spec, what)
        return rng.integers(int(lo), int(hi), n, endpoint=True).astype(float)
    return np.full(n, _support(spec, what)[0])


@dataclass(frozen=True)
class Sweep:
    """A loaded, checked sweep file."""

    file: Path
    scenario: str  # the base scenario (name or resolved file)
    samples: int
    seed: int
    loop: str
    parameters: tuple[Parameter, ...]
    base: Mapping[str, Any]  # merged parameters of the base scenario
    source: str

    @property
    def columns(self) -> tuple[str, ...]:
        """Sampled-parameter columns of the results table, in file order."""
        return tuple(c for p in self.parameters for c in p.columns)

    @property
    def integer_columns(self) -> tuple[str, ...]:
        """The columns drawn as ``integers`` (a noise seed): int in the rows and the table."""
        return tuple(c for p in self.parameters if "integers" in p.spec for c in p.columns)

    def draws(self) -> list[tuple[tuple[float, ...], ...]]:
        """Per run, per parameter, the drawn values (reproducible from ``seed``; ints for
        an ``integers`` parameter)."""
        per_param = [(p.draw(self.samples, self.seed, _base_value(self.base, p)),
                      int if "integers" in p.spec else float) for p in self.parameters]
        return [tuple(tuple(kind(v) for v in arr[i]) for arr, kind in per_param)
                for i in range(self.samples)]

    def merged_for(self, values: tuple[tuple[float, ...], ...]) -> dict[str, Any]:
        """The base parameters with one run's draws applied."""
        merged = copy.deepcopy(dict(self.base))
        for p, v in zip(self.parameters, values, strict=True):
            p.apply(merged, v)
        return merged

    def scenario_for(self, values: tuple[tuple[float, ...], ...]) -> Scenario:
        """The validated scenario of one run."""
        return scenario_from_parameters(self.merged_for(values), f"{self.source} (sweep run)")


def _base_value(base: Mapping[str, Any], p: Parameter) -> Any:
    if p.path == "current":
        return None
    section, _, key = p.path.partition(".")
    v = (base.get(section) or {}).get(key)
    if v is None:
        fields = {f.name: f for f in dataclasses.fields(SECTIONS[section])}
        d = fields[key].default
        v = None if d is dataclasses.MISSING else d
    return v


def load_sweep(path: str | Path, check_run: Callable[[Scenario], None] | None = None) -> Sweep:
    """Read and check a sweep file (module docstring); nothing is run.

    ``check_run`` (default: :func:`~glider_ros.model.simulate.build_mission`) is applied to
    the scenario of every extreme of every distribution.

    Raises
    ------
    GliderConfigError
        Naming the file and the parameter: unknown path, bad distribution, or an extreme
        outside the parameter's valid range.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise GliderConfigError(f"{path}: cannot read the sweep file: {exc.strerror or exc}"
                                ) from None
    except yaml.YAMLError as exc:
        raise GliderConfigError(f"{path}: {yaml_error_text(exc)}") from None
    except UnicodeDecodeError:
        raise GliderConfigError(f"{path}: not a text (UTF-8) file") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("sweep"), dict):
        raise GliderConfigError(f"{path}: a sweep file has a 'sweep:' mapping (and "
                                "'parameters:')")
    unknown = sorted(set(doc) - {"sweep", "parameters"})
    if unknown:
        raise GliderConfigError(f"{path}: unknown top-level key(s) {unknown}")
    head = doc["sweep"]
    extra = sorted(set(head) - {"scenario", "samples", "seed", "loop", "description"})
    if extra:
        raise GliderConfigError(f"{path}: sweep: unknown key(s) {extra}")
    for key in ("scenario", "samples", "seed"):
        if key not in head:
            raise GliderConfigError(f"{path}: sweep.{key} is missing")
    samples, seed = head["samples"], head["seed"]
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise GliderConfigError(f"{path}: sweep.samples must be an integer >= 1")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise GliderConfigError(f"{path}: sweep.seed must be an integer >= 0")
    loop = head.get("loop", "fast")
    if loop not in LOOPS:
        raise GliderConfigError(f"{path}: sweep.loop must be one of {list(LOOPS)}")
    scen = str(head["scenario"])
    local = path.parent / scen
    if local.suffix in (".yaml", ".yml") and local.exists():
        scen = str(local.resolve())
    base, source, _ = scenario_parameters(scen)
    params_doc = doc.get("parameters") or {}
    if not isinstance(params_doc, dict):
        raise GliderConfigError(f"{path}: parameters: a mapping 'section.key: distribution'")
    for k, v in params_doc.items():
        if not isinstance(v, Mapping):
            raise GliderConfigError(f"{path}: parameters.{k}: a distribution is a mapping "
                                    f"(e.g. {{uniform: [low, high]}}), got {v!r}")
    params = tuple(Parameter(str(k), v) for k, v in params_doc.items())
    check = check_run or (lambda sc: build_mission(sc))
    for p in params:
        try:
            base_value = p.check_spec(base)
            ends = p.extremes(base_value)
        except GliderConfigError as exc:
            raise GliderConfigError(f"{path}: {exc}") from None
        for values in ends:
            merged = copy.deepcopy(base)
            p.apply(merged, values)
            shown = values[0] if len(values) == 1 else list(values)
            try:
                check(scenario_from_parameters(merged, "sweep"))
            except (GliderConfigError, ValueError, ArithmeticError) as exc:
                raise GliderConfigError(
                    f"{path}: parameters.{p.path}: {shown} is outside the valid range: "
                    f"{exc}") from None
    return Sweep(path, scen, samples, seed, loop, params, base, source)
