"""The one ``progress=`` convention of the public API.

Every function that can take long accepts ``progress``:

* ``False`` or ``None``: silent;
* ``True``: a tqdm bar on stderr (rate and remaining time counted from the first report of
  zero done, so compiling the solver does not inflate the estimate);
* a callable: called as ``progress(done, total)`` — both floats in the function's own unit
  (simulated seconds, model runs, evaluations); ``total`` may grow as work is found.

:func:`damperlab.calibrate` is the one exception in what its callable receives:
``progress(method, evaluations, best_cost)``, as the methods it compares count their own runs.
"""

from __future__ import annotations

import sys
from typing import Callable

Progress = Callable[[float, float], None]


def progress_callback(progress, description: str, unit: str = "") -> tuple[Progress | None, Callable[[], None]]:
    """``(callback or None, close)`` for a ``progress`` argument (see the module docstring)."""
    if progress is None or progress is False:
        return None, lambda: None
    if callable(progress):
        return progress, lambda: None
    if progress is not True:
        from .errors import InputError

        raise InputError(f"progress={progress!r}: expected True, False or a callable progress(done, total)")
    from tqdm import tqdm

    suffix = f" {unit}" if unit else ""
    bar = tqdm(total=1.0, desc=description, file=sys.stderr, leave=False,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f}" + suffix +
                          " [{elapsed}<{remaining}]")

    def update(done: float, total: float) -> None:
        if done == 0:  # (re)start: the clock of the rate and remaining time starts now
            bar.reset(total=total)
        bar.total = total
        bar.n = done
        bar.refresh()
    return update, bar.close


def calibration_progress(progress) -> tuple[Callable | None, Callable[[], None]]:
    """``(callback or None, close)`` for :func:`damperlab.calibrate`'s ``progress``: True gives a
    bar of model runs per method with the best cost so far; a callable is used as it is."""
    if progress is None or progress is False:
        return None, lambda: None
    if callable(progress):
        return progress, lambda: None
    if progress is not True:
        from .errors import InputError

        raise InputError(f"progress={progress!r}: expected True, False or a callable "
                         "progress(method, evaluations, best_cost)")
    from tqdm import tqdm

    bar = tqdm(desc="calibrate", unit="run", file=sys.stderr, leave=False)
    current: list[str] = []

    def update(method: str, evaluations: int, best_cost: float) -> None:
        if current != [method]:  # each method of a comparison counts its own model runs
            current[:] = [method]
            bar.reset()
            bar.set_description(f"calibrate ({method})", refresh=False)
        bar.set_postfix_str(f"best cost {best_cost:.4g}", refresh=False)
        bar.update(evaluations - bar.n)
    return update, bar.close
