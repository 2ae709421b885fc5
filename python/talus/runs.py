"""Run folders read back: what ``talus run`` and ``talus sweep`` write, as tables.

A table is a pandas DataFrame when pandas is installed (and not refused with
``pandas=False``), else a dict of numpy arrays, one per column (numbers as float64, columns of
``true``/``false`` as bool, other text as str). Column names are those of the files, with
their unit as a suffix (``time_s``, ``potential_J``, ``x_m``, ``v_front_m_per_s``).
"""

import csv
import json
from bisect import bisect_left
from os import PathLike, fspath
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import numpy as np

try:
    import pandas as _pd
except ImportError:  # pandas is optional
    _pd = None

Table = Any  # a pandas.DataFrame, or a dict of column name -> numpy array


def _column(values: List[str]) -> np.ndarray:
    """One CSV column as an array: float64 if every value reads as a number (NaN and inf
    included), bool if every value is true or false, else str."""
    try:
        return np.array([float(v) for v in values], dtype=np.float64)
    except ValueError:
        pass
    if values and all(v in ("true", "false") for v in values):
        return np.array([v == "true" for v in values], dtype=bool)
    return np.array(values, dtype=str)


def read_csv(path: Union[str, PathLike], pandas: Optional[bool] = None) -> Table:
    """The CSV file at ``path`` (a header line, then rows) as a table."""
    path = Path(path)
    if _use_pandas(pandas):
        return _pd.read_csv(path)
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file, expected a header line")
    head, body = rows[0], [r for r in rows[1:] if r]
    for k, r in enumerate(body):
        if len(r) != len(head):
            raise ValueError(f"{path}: line {k + 2}: {len(r)} fields for {len(head)} columns")
    return {name: _column([r[c] for r in body]) for c, name in enumerate(head)}


def _use_pandas(pandas: Optional[bool]) -> bool:
    if pandas and _pd is None:
        raise ImportError("pandas=True but pandas is not installed (pip install pandas)")
    return _pd is not None if pandas is None else bool(pandas)


class Run:
    """A run folder (``talus run``'s output) or a sweep folder (``talus sweep``'s).

    Tables (see the module's doc): ``energy`` (energy.csv, J: the budget over time),
    ``front`` (front.csv: front position, m, and velocity, m/s), ``slices`` (slices.csv:
    energy dissipated per slice along X by kind, J), ``deposit_profile`` (thickness along X,
    m), ``deposit_outline_plan`` and ``deposit_outline_side`` (the deposit's outline loops, m),
    ``frame(t)`` (the bricks at a time: id, position m, quaternion, velocity m/s, angular
    velocity rad/s), ``comparison`` (a sweep's comparison of its runs). Dicts: ``summary``
    (summary.json) and ``deposit`` (deposit.json: L, R, W, H in cm, angles in deg).
    A missing file raises FileNotFoundError naming the observer or command that writes it.
    """

    def __init__(self, path: Union[str, PathLike], pandas: Optional[bool] = None):
        self.path = Path(fspath(path))
        if not self.path.is_dir():
            raise FileNotFoundError(f"{self.path}: not a run folder (no such directory)")
        self.pandas = _use_pandas(pandas)

    def __repr__(self) -> str:
        return f"talus.Run({str(self.path)!r})"

    def _file(self, name: str, writer: str) -> Path:
        p = self.path / name
        if not p.is_file():
            raise FileNotFoundError(f"{p}: not in the run folder ({writer} writes it)")
        return p

    def _table(self, name: str, writer: str) -> Table:
        return read_csv(self._file(name, writer), pandas=self.pandas)

    def _json(self, name: str, writer: str) -> Dict[str, Any]:
        return json.loads(self._file(name, writer).read_text(encoding="utf-8"))

    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json: steps, simulated_s and wall_s (s), bricks, dt (s), the final energy
        budget (J), the balance error as a fraction of the energy released, and more."""
        return self._json("summary.json", "talus run")

    @property
    def energy(self) -> Table:
        """energy.csv: time_s, potential_J, kinetic_{x,y,z}_J, kinetic_rotation_J,
        stored_elastic_J, dissipated_<mechanism>_<a>_<b>_J per material pair, dissipated_total_J,
        balance_error_J (J, at every output time)."""
        return self._table("energy.csv", "the `energy` observer")

    @property
    def front(self) -> Table:
        """front.csv: time_s, x_front_m (front position along X), v_front_m_per_s."""
        return self._table("front.csv", "the `front` observer")

    @property
    def slices(self) -> Table:
        """slices.csv: x_min_m, x_max_m of each slice along X and the energy dissipated in it
        over the run by kind (J)."""
        return self._table("slices.csv", "the `slices` observer")

    @property
    def deposit(self) -> Dict[str, Any]:
        """deposit.json: L_cm, R_cm, W_cm, H_cm, X_CM_cm, phi_cm_deg, phi_ap_deg, the tail and
        tip positions (m), the bricks kept and excluded, and how they were chosen."""
        return self._json("deposit.json", "the report (`talus report`, a run with frames)")

    @property
    def deposit_profile(self) -> Table:
        """deposit-profile.csv: x_m, thickness_m of the deposit along X."""
        return self._table("deposit-profile.csv", "the report")

    @property
    def deposit_outline_plan(self) -> Table:
        """deposit-outline-plan.csv: loop (index of a closed outline), x_m, z_m."""
        return self._table("deposit-outline-plan.csv", "the report")

    @property
    def deposit_outline_side(self) -> Table:
        """deposit-outline-side.csv: loop, x_m, y_m."""
        return self._table("deposit-outline-side.csv", "the report")

    @property
    def frame_times(self) -> np.ndarray:
        """Times (s) of the frames the `frames` observer wrote, increasing."""
        index = read_csv(self._file("frames/index.csv", "the `frames` observer"), pandas=False)
        return index["time_s"]

    def frame(self, time: float) -> Table:
        """The bricks in the frame nearest to ``time`` (s): id, x, y, z (m), qw, qi, qj, qk
        (unit quaternion of the principal frame), vx, vy, vz (m/s), wx, wy, wz (rad/s)."""
        index = read_csv(self._file("frames/index.csv", "the `frames` observer"), pandas=False)
        times = list(index["time_s"])
        if not times:
            raise ValueError(f"{self.path / 'frames'}: no frame")
        k = bisect_left(times, time)
        if k == len(times) or (k > 0 and time - times[k - 1] <= times[k] - time):
            k -= 1
        return read_csv(self.path / "frames" / str(index["file"][k]), pandas=self.pandas)

    @property
    def comparison(self) -> Table:
        """A sweep's comparison.csv: one row per run (variant, seed, steps, energy balance,
        dissipation shares in %, deposit measurements in cm and deg), or a kept copy named
        ``*-comparison.csv`` (as docs/baseline-run/seeds-comparison.csv)."""
        p = self.path / "comparison.csv"
        if not p.is_file():
            kept = sorted(self.path.glob("*-comparison.csv"))
            if len(kept) != 1:
                raise FileNotFoundError(f"{p}: not in the folder (`talus sweep` writes it)")
            p = kept[0]
        return read_csv(p, pandas=self.pandas)

    @property
    def runs(self) -> Dict[str, "Run"]:
        """The runs of a sweep folder by name: its sub-folders holding a summary.json."""
        return {
            d.name: Run(d, pandas=self.pandas)
            for d in sorted(self.path.iterdir())
            if (d / "summary.json").is_file()
        }


def open_run(path: Union[str, PathLike], pandas: Optional[bool] = None) -> Run:
    """Opens the run (or sweep) folder at ``path``; ``pandas``: tables as DataFrames (default:
    when pandas is installed) or, with False, dicts of numpy arrays."""
    return Run(path, pandas=pandas)
