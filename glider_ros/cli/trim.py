"""glider-trim: the steady glide (straight or spiral) of a vehicle for a glide angle.

Prints the equilibrium the thesis' section 3.1 defines (eqs. 3.6–3.14): ballast, movable-mass
position, attitude, speeds and, for a spiral, helix radius and period.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence

from glider_ros.cli.output import OneLineParser, pipe_safe
from glider_ros.model.equilibria import (
    Equilibrium,
    feasible_glide_angles,
    spiral_glide,
    steady_residual,
    straight_glide,
)
from glider_ros.model.params import GliderConfigError, load_vehicle

PROG = "glider-trim"

EPILOG = """\
examples:
  glider-trim config/rogue_2d.yaml --xi -30 --speed 0.3
      downward straight glide at 0.3 m/s (ROGUE: m_b = 1.3541 kg)
  glider-trim config/rogue_2d.yaml --xi -45 --ballast 1.354
      the glide a ballast of 1.354 kg gives at -45 deg
  glider-trim config/slocum_3d.yaml --xi 30 --speed 0.3 --roll 20 --json
      upward spiral at 20 deg roll, as JSON (SI units, angles in *_deg)

Angles are in degrees on the command line (xi + up, roll + right wing down); JSON keys are
the thesis symbols in SI units with angles in degrees under a _deg suffix; radius and period
are null for a straight glide; vehicle_file is the first file's path, override_files the
later ones (a list, empty for one file). Exit status 2 on a bad file or an infeasible request.
"""


def _number(unit: str, positive: bool = False) -> Callable[[str], float]:
    """argparse type: a finite number (``positive``: > 0) of ``unit``; a refusal says what
    was expected and what was given (``--speed inf``, ``nan``, ``-0.3``, ``0``)."""
    want = f"a finite number{' > 0' if positive else ''} ({unit})"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}") from None
        if not math.isfinite(value) or (positive and not value > 0.0):
            raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}")
        return value
    return parse


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0],
                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vehicle", nargs="+", metavar="PARAMS_FILE",
                   help="ROS 2 parameter file(s) with a 'vehicle:' section, e.g. "
                        "config/slocum_3d.yaml; later files override earlier ones")
    p.add_argument("--xi", type=_number("deg"), required=True, metavar="DEG",
                   help="glide path angle xi_d in degrees, + up, - down")
    speed = p.add_mutually_exclusive_group(required=True)
    speed.add_argument("--speed", type=_number("m/s", positive=True), metavar="M_S",
                       help="speed V_d in m/s")
    speed.add_argument("--ballast", type=_number("kg"), metavar="KG", help="ballast m_bd in kg")
    turn = p.add_mutually_exclusive_group()
    turn.add_argument("--roll", type=_number("deg"), metavar="DEG",
                      help="spiral glide at this roll angle phi_d in degrees")
    turn.add_argument("--r-p2", type=_number("m"), metavar="M",
                      help="spiral glide with this lateral movable-mass offset r_P2 in m")
    p.add_argument("--r-p3", type=_number("m"), default=0.04, metavar="M",
                   help="fixed vertical movable-mass position r_P3 in m (default 0.04)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    return p


def _text(eq: Equilibrium, source: str, feasible: tuple[float, float], residual: float) -> str:
    deg = math.degrees
    title = "Straight glide" if eq.kind == "straight" else "Spiral glide"
    lines = [
        f"{title} of {source}",
        f"  glide angle      xi     {deg(eq.xi):10.3f} deg  (feasible: xi <= "
        f"{deg(feasible[0]):.3f} or xi >= {deg(feasible[1]):.3f} deg)",
        f"  speed            V      {eq.V:10.4f} m/s  (vertical {eq.vertical_speed:+.4f} m/s)",
        f"  ballast          m_b    {eq.m_b:10.4f} kg   (net buoyancy m_0 {eq.m0:+.4f} kg)",
        f"  movable mass     r_P    ({eq.r_p[0]:+.4f}, {eq.r_p[1]:+.4f}, {eq.r_p[2]:+.4f}) m",
        f"  pitch            theta  {deg(eq.theta):10.3f} deg",
        f"  roll             phi    {deg(eq.phi):10.3f} deg",
        f"  angle of attack  alpha  {deg(eq.alpha):10.3f} deg",
        f"  sideslip         beta   {deg(eq.beta):10.3f} deg",
        f"  body velocity    v      ({eq.v[0]:.4f}, {eq.v[1]:+.4f}, {eq.v[2]:+.4f}) m/s",
    ]
    if eq.kind == "spiral":
        turn = "right" if eq.omega3 > 0.0 else "left"
        lines += [
            f"  turn rate        omega3 {eq.omega3:+10.6f} rad/s ({deg(eq.omega3):+.4f} deg/s, "
            f"turning {turn})",
            f"  helix radius            {eq.radius:10.2f} m",
            f"  helix period            {eq.period:10.1f} s",
        ]
    lines.append(f"  steady residual         {residual:10.1e}  (max |derivative|, SI)")
    return "\n".join(lines)


@pipe_safe
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``glider-trim``; returns the exit status."""
    args = _parser().parse_args(argv)
    source = " + ".join(args.vehicle)
    try:
        veh = load_vehicle(*args.vehicle)
        xi = math.radians(args.xi)
        kwargs = {"V": args.speed, "m_b": args.ballast, "r_p3": args.r_p3}
        if args.roll is None and args.r_p2 is None:
            eq = straight_glide(veh, xi, **kwargs)
        else:
            roll = None if args.roll is None else math.radians(args.roll)
            eq = spiral_glide(veh, xi, phi=roll, r_p2=args.r_p2, **kwargs)
    except GliderConfigError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    feasible = feasible_glide_angles(veh)
    residual = steady_residual(eq, veh)
    if args.json:
        doc = {"vehicle_file": args.vehicle[0], "override_files": args.vehicle[1:],
               **eq.as_dict(), "xi_deg": args.xi,
               "feasible_xi_deg": [math.degrees(f) for f in feasible],
               "steady_residual": residual}
        print(json.dumps(doc, indent=2))
    else:
        print(_text(eq, source, feasible, residual))
    return 0


if __name__ == "__main__":
    sys.exit(main())
