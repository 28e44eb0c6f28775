"""Shared test data of the model tests: the config directory and the two vehicle sets."""

from __future__ import annotations

from pathlib import Path

from glider_ros.model.params import load_vehicle

CONFIG = Path(__file__).resolve().parent.parent / "config"
ROGUE_FILE = CONFIG / "rogue_2d.yaml"  # vertical-plane set (thesis Tables 2.1, 2.2)
SLOCUM_FILE = CONFIG / "slocum_3d.yaml"  # 3D set (thesis Tables 2.3, 2.4)
ROGUE = load_vehicle(ROGUE_FILE)
SLOCUM = load_vehicle(SLOCUM_FILE)
