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
