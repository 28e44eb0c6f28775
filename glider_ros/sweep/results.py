"""Sweep results: the journal rows are written to as they arrive, then one Parquet table, a
JSON summary and figures (docs/SWEEPS.md "Results").

Files in the output directory:

``journal.jsonl``
    One JSON row per finished run, appended and fsynced as each arrives (what ``--resume``
    reads; a torn last line from a kill is ignored).
``results.parquet``
    The rows sorted by run number with a fixed schema: the same sweep file and seed give the
    identical file.
``summary.json``
    Outcome counts, success rate (reached / runs) with its Wilson 95 % interval, percentiles
    of the miss distance (closest approach), surfacing distance, mission time and energy (Wh
    by consumer, total, Wh/km), the sensitivity ranking, simulated, wall and worker CPU time.
``figures/``
    miss_distance.png, success_vs_current.png (when the current is sampled), tracks.png,
    sensitivity.png.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from glider_ros.sweep.run import ENERGY_COLUMNS, FAILED, METRIC_COLUMNS

__all__ = [
    "FIGURES",
    "Journal",
    "atomic_write",
    "read_table",
    "summarize",
    "wilson_interval",
    "write_figures",
    "write_table",
]

FIGURES = ("miss_distance.png", "success_vs_current.png", "tracks.png", "sensitivity.png")
PERCENTILES = (5, 25, 50, 75, 95)
Z95 = 1.959963984540054  # two-sided 95 % normal quantile
MAX_TRACKS = 300  # tracks drawn in tracks.png


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file, fsync, rename."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class Journal:
    """The append-only ``journal.jsonl`` of finished runs (one row per run number)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[int, dict[str, Any]] = {}
        if path.exists():
            for line in path.read_text(encoding="utf-8").splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line torn by a kill: that run is run again
                self.rows.setdefault(int(row["run"]), row)
        self._fh = None

    def add(self, rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
        """Append the rows whose run is not there yet (one write and one fsync for all of
        them, a task's worth); returns those new rows."""
        new: dict[int, dict[str, Any]] = {}
        for row in rows:
            run = int(row["run"])
            if run not in self.rows and run not in new:
                new[run] = row
        if not new:
            return []
        if self._fh is None:
            self._fh = open(self.path, "a", encoding="utf-8")
        self._fh.write("".join(json.dumps(r, allow_nan=False) + "\n" for r in new.values()))
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self.rows.update(new)
        return list(new.values())

    def close(self) -> None:
        """Close the file (rows stay readable)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _schema(columns: Sequence[str], integers: Sequence[str] = ()) -> pa.Schema:
    track = pa.list_(pa.float64())
    return pa.schema(
        [("run", pa.int64())]
        + [(c, pa.int64() if c in integers else pa.float64()) for c in columns]
        + [("outcome", pa.string()), ("error", pa.string()), ("loop", pa.string())]
        + [(c, pa.float64()) for c in METRIC_COLUMNS]
        + [("track_north", track), ("track_east", track), ("track_depth", track)])


def write_table(path: Path, rows: Iterable[dict[str, Any]], columns: Sequence[str],
                integers: Sequence[str] = ()) -> None:
    """The results table (rows sorted by run) to ``path``, atomically; the sampled
    ``integers`` columns (noise seeds) as int64."""
    schema = _schema(columns, integers)
    ordered = sorted(rows, key=lambda r: int(r["run"]))
    table = pa.Table.from_pylist([{f.name: r.get(f.name) for f in schema} for r in ordered],
                                 schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    atomic_write(path, sink.getvalue().to_pybytes())


def read_table(path: Path) -> pa.Table:
    """The results table at ``path``."""
    return pq.read_table(path)


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n (the 95 % interval by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (min(p, max(0.0, mid - half)), max(p, min(1.0, mid + half)))  # p inside


def _stats(values: Sequence[float | None]) -> dict[str, float] | None:
    v = np.array([x for x in values if x is not None], float)
    if v.size == 0:
        return None
    out = {f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES}
    out.update(mean=float(v.mean()), max=float(v.max()), n=int(v.size))
    return out


def _spearman(x: np.ndarray, y: np.ndarray) -> float | None:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0.0 or np.ptp(y[ok]) == 0.0:
        return None
    from scipy.stats import spearmanr

    return float(spearmanr(x[ok], y[ok]).statistic)


def sensitivity(rows: Sequence[dict[str, Any]], columns: Sequence[str],
                metric: str = "closest_approach_m") -> list[dict[str, Any]]:
    """Sampled columns ranked by |Spearman ρ| with ``metric`` (runs that finished); a noise
    seed (``*.seed``) names streams, not a quantity, and is not ranked."""
    ok = [r for r in rows if r["outcome"] != FAILED and r.get(metric) is not None]
    y = np.array([r[metric] for r in ok], float)
    out = []
    for c in columns:
        if c.endswith(".seed"):
            continue
        x = np.array([np.nan if r.get(c) is None else r[c] for r in ok], float)
        rho = _spearman(x, y)
        if rho is not None:
            out.append({"parameter": c, "spearman_rho": rho})
    return sorted(out, key=lambda d: -abs(d["spearman_rho"]))


def summarize(rows: Sequence[dict[str, Any]], columns: Sequence[str],
              head: dict[str, Any]) -> dict[str, Any]:
    """The summary document (module docstring); ``head`` is put first (sweep, timing)."""
    n = len(rows)
    outcomes: dict[str, int] = {}
    for r in rows:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    reached = outcomes.get("reached", 0)
    lo, hi = wilson_interval(reached, n)
    finished = [r for r in rows if r["outcome"] != FAILED]
    return {
        **head,
        "runs": n,
        "failed": outcomes.get(FAILED, 0),
        "outcomes": dict(sorted(outcomes.items())),
        "loops": dict(sorted(Counter(r.get("loop") or "none" for r in rows).items())),
        "success_rate": reached / n if n else None,
        "success_rate_ci95": [lo, hi],
        "closest_approach_m": _stats([r["closest_approach_m"] for r in finished]),
        "surfacing_distance_m": _stats([r["surfacing_distance_m"] for r in finished]),
        "mission_time_s": _stats([r["mission_time_s"] for r in finished]),
        "energy": {k: _stats([r.get(k) for r in finished]) for k in ENERGY_COLUMNS},
        "sensitivity_closest_approach": sensitivity(rows, columns),
        "errors": sorted({r["error"] for r in rows if r.get("error")})[:20],
        "sim_time_total_s": float(sum(r["sim_time_s"] or 0.0 for r in finished)),
    }


def write_figures(out: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str],
                  planar: bool) -> list[Path]:
    """The figures of the module docstring into ``out`` (created); returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    done = [r for r in rows if r["outcome"] != FAILED]
    written = []

    def save(fig: Any, name: str) -> None:
        tmp = out / f".{name}.tmp.png"
        fig.savefig(tmp, dpi=110)
        plt.close(fig)
        os.replace(tmp, out / name)
        written.append(out / name)

    miss = np.array([r["closest_approach_m"] for r in done
                     if r["closest_approach_m"] is not None], float)
    surf = np.array([r["surfacing_distance_m"] for r in done
                     if r["surfacing_distance_m"] is not None], float)
    fig, ax = plt.subplots(figsize=(7, 4))
    if miss.size:
        ax.hist(miss, bins=min(40, max(5, miss.size // 5)), alpha=0.7, label="closest approach")
    if surf.size:
        ax.hist(surf, bins=min(40, max(5, surf.size // 5)), alpha=0.5, label="surfacing distance")
    ax.set_xlabel("distance to the target (m)")
    ax.set_ylabel("runs")
    ax.set_title(f"miss distance, {len(done)} runs")
    ax.legend()
    save(fig, "miss_distance.png")

    if "current.speed" in columns:
        speed = np.array([r["current.speed"] for r in rows], float)
        ok = np.array([r["outcome"] == "reached" for r in rows], float)
        edges = np.linspace(speed.min(), speed.max() + 1e-12, 9)
        idx = np.clip(np.digitize(speed, edges) - 1, 0, len(edges) - 2)
        mids, rate, err = [], [], []
        for b in range(len(edges) - 1):
            sel = idx == b
            if sel.any():
                k, m = int(ok[sel].sum()), int(sel.sum())
                lo, hi = wilson_interval(k, m)
                mids.append(0.5 * (edges[b] + edges[b + 1]))
                rate.append(k / m)
                err.append((k / m - lo, hi - k / m))
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.errorbar(mids, rate, yerr=np.array(err).T, fmt="o-", capsize=3)
        ax.set_xlabel("current speed (m/s)")
        ax.set_ylabel("success rate (95 % interval)")
        ax.set_ylim(-0.05, 1.05)
        save(fig, "success_vs_current.png")

    fig, ax = plt.subplots(figsize=(7, 6))
    colors = {"reached": "tab:green", "missed": "tab:orange", "timeout": "tab:red"}
    for r in done[:MAX_TRACKS]:
        a = np.array(r["track_north"])
        b = np.array(r["track_depth"] if planar else r["track_east"])
        ax.plot(b if not planar else a, a if not planar else b, lw=0.5, alpha=0.5,
                color=colors.get(r["outcome"], "tab:gray"))
    if planar:
        ax.invert_yaxis()
        ax.set_xlabel("north (m)")
        ax.set_ylabel("depth (m)")
    else:
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("tracks (green reached, orange missed, red timeout)")
    save(fig, "tracks.png")

    ranking = sensitivity(rows, columns)
    fig, ax = plt.subplots(figsize=(7, max(2.5, 0.4 * len(ranking) + 1)))
    names = [d["parameter"] for d in ranking][::-1]
    ax.barh(names, [abs(d["spearman_rho"]) for d in ranking][::-1])
    ax.set_xlabel("|Spearman rho| with the closest approach")
    ax.set_xlim(0, 1)
    ax.set_title("sensitivity of the miss distance")
    fig.tight_layout()
    save(fig, "sensitivity.png")
    return written
