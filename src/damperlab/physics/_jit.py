"""The one numba decorator used by every compiled function (cached, so a new process reuses the code).

Compiled without numba's reference-counting runtime (``_nrt=False``): none of these
functions allocates (the solver's work arrays come from Python), and with the runtime on,
the atomic reference count taken on every array argument of every call was about 40 % of
a solver step (measured with ``perf``). Reciprocals and fused multiply–adds are allowed
(``arcp``, ``contract``): results change in the last bits only, and stay deterministic on
one machine.

numba's cache checks only the source file of the function it caches, while the solver's
cached code contains the model from other files (a documented numba limitation). So the
caches in the package are dropped whenever any source with compiled code changes.
"""

import hashlib
from pathlib import Path

from numba import config, njit

OPTIONS = dict(fastmath={"arcp", "contract"}, error_model="numpy", _nrt=False)


def _drop_stale_caches(package: Path) -> None:
    sources = [p for p in sorted(package.rglob("*.py")) if "@jit" in p.read_text(encoding="utf-8")]
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    stamp = package / "__pycache__" / "numba-sources.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for cached in package.rglob("*.nb[ic]"):
            cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only installation: its sources do not change
        pass


if not config.DISABLE_JIT:
    _drop_stale_caches(Path(__file__).resolve().parents[1])

jit = njit(cache=True, **OPTIONS)
