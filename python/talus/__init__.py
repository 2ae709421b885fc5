"""talus from Python: discrete-element simulation of rock avalanches.

SI units throughout (m, s, kg, N, J, rad; degrees only where a scenario field says so).

- ``Scenario.load(path)``: a scenario file, its values got and set by the field paths of
  ``talus sweep`` (``sc["dt"] = 2e-5``), checked as ``talus check`` checks it, saved as RON.
- ``run(scenario, out=..., threads=...)``: a run as ``talus run`` makes it, with its progress
  shown; returns the run folder opened (``Run``).
- ``Simulation(scenario)``: step from Python (``advance``), the state as numpy arrays
  (``bodies()``, ``contacts()``, ``positions``...), the energy budget (``budget()``),
  checkpoints (``save_checkpoint``, ``restore``), Python observers (``observe``).
- ``open_run(dir)``: a run folder (or a sweep's) read back: summary, energy, front, slices,
  deposit, frames at a time, sweep comparisons, as pandas DataFrames when pandas is installed,
  else dicts of numpy arrays.

Errors: ``ScenarioError`` (a ValueError whose message is the command line's,
``file:line:column: entry: what``), ``RunError`` (a run that failed or the watchdog stopped).
"""

from os import PathLike
from typing import Callable, Iterable, Optional, Union

from ._talus import (
    Bodies,
    Contacts,
    RunError,
    Scenario,
    ScenarioError,
    Simulation,
    Supports,
    View,
    __version__,
)
from ._talus import run as _run
from .runs import Run, open_run

__all__ = [
    "Bodies",
    "Contacts",
    "Run",
    "RunError",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "Supports",
    "View",
    "__version__",
    "open_run",
    "run",
]


def run(
    scenario: Union[Scenario, str, PathLike],
    out: Optional[Union[str, PathLike]] = None,
    threads: int = 0,
    quiet: bool = False,
    fresh: bool = False,
    from_checkpoint: Optional[Union[str, PathLike]] = None,
    prepared: Optional[Union[str, PathLike]] = None,
    observers: Iterable[Callable[[View], None]] = (),
    pandas: Optional[bool] = None,
) -> Run:
    """Run ``scenario`` as ``talus run`` does and return its run folder, opened.

    ``scenario``: a ``Scenario`` (edited or not) or the path of a scenario file. ``out``: the
    run folder (default ``runs/<name>``). ``threads``: solver threads (0: one per core; the
    results do not depend on it). ``quiet``: no progress bar (else drawn on stderr when it is
    a terminal, a line a minute otherwise). ``fresh``: pour the packing again even if the folder
    holds ``prepared.json``. ``from_checkpoint``: start from a checkpoint. ``prepared``: start
    from another run's ``prepared.json``. ``observers``: callables ``f(view)`` called with a
    ``View`` (time in s, the bodies' and contacts' arrays in SI units) at every output time of
    the scenario (every ``output_interval`` seconds of simulated time). ``pandas``: tables of
    the returned ``Run`` as DataFrames (default: when pandas is installed).

    Raises ``ScenarioError`` for a scenario that cannot be used, ``RunError`` for a failed run
    (``exit_code`` 2, or 3 when the watchdog stopped it), and an observer's own exception.
    """
    folder = _run(
        scenario,
        out=None if out is None else str(out),
        threads=threads,
        quiet=quiet,
        fresh=fresh,
        from_checkpoint=None if from_checkpoint is None else str(from_checkpoint),
        prepared=None if prepared is None else str(prepared),
        observers=list(observers),
    )
    return open_run(folder, pandas=pandas)
