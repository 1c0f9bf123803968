"""The one numba decorator used by every compiled function (cached, so a new process reuses the code).

Compiled without numba's reference-counting runtime (``_nrt=False``): none of these
functions allocates (the solver's work arrays come from Python), and with the runtime on,
the atomic reference count taken on every array argument of every call was about 40 % of
a solver step (measured with ``perf``). Reciprocals and fused multiply–adds are allowed
(``arcp``, ``contract``): results change in the last bits only, and stay deterministic on
one machine.

numba's cache checks only the source file of the function it caches, while the solver's
cached code contains the model from other files (a documented numba limitation). So the
package's caches are dropped whenever any source with compiled code changes, in whichever
folder numba keeps them (``NUMBA_CACHE_DIR``, the package's ``__pycache__``, or numba's
user-wide cache). A process that was already running when the sources changed (a notebook
kernel, a Dask worker) still holds the old code and must be restarted.
"""

import hashlib
import os
from pathlib import Path

from numba import config, njit

OPTIONS = dict(fastmath={"arcp", "contract"}, error_model="numpy", _nrt=False)
STAMP = "damperlab-sources.sha256"


def _cache_dirs(sources: list[Path]) -> dict[Path, bool]:
    """The folders numba may cache the functions of ``sources`` in → whether it writes there."""
    from numba.core.caching import _CacheLocator
    from numba.misc.appdirs import AppDirs

    dirs = {}
    for source in sources:
        sub = _CacheLocator.get_suitable_cache_subpath(str(source))
        if config.CACHE_DIR:
            dirs[Path(config.CACHE_DIR) / sub] = True
            continue
        in_tree = source.parent / "__pycache__"
        writable = os.access(in_tree if in_tree.is_dir() else source.parent, os.W_OK)
        dirs[in_tree] = writable
        dirs[Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / sub] = not writable
    return dirs


def compiled_sources(texts: dict) -> list:
    """The sources (path → bytes) holding compiled code: a cached ``@jit`` function, or one compiled inline into
    another file's (an ``njit(`` decorator, as :mod:`damperlab.physics.gas_exchange`'s), which numba's cache of that
    other file does not check."""
    return [p for p, text in texts.items() if b"@jit" in text or b"njit(" in text]


def _drop_stale_caches(package: Path) -> None:
    """Drop numba's caches of this package unless they were written from the present sources."""
    try:
        texts = {p: p.read_bytes() for p in sorted(package.rglob("*.py"))}
        sources = compiled_sources(texts)
        digest = hashlib.sha256(b"".join(texts[p] for p in sources)).hexdigest()
        for folder, used in _cache_dirs(sources).items():
            stamp = folder / STAMP
            if stamp.is_file() and stamp.read_text() == digest:
                continue
            for cached in folder.glob("*.nb[ic]"):
                cached.unlink(missing_ok=True)
            if used:  # numba writes its next caches here: mark them as of these sources
                folder.mkdir(parents=True, exist_ok=True)
                stamp.write_text(digest)
    except OSError:  # unreadable or read-only: an installation, whose sources do not change
        pass


if not config.DISABLE_JIT:
    _drop_stale_caches(Path(__file__).resolve().parents[1])

jit = njit(cache=True, **OPTIONS)
