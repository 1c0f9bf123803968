"""The study store: every finished run on disk, keyed by what produced it, so a study resumes.

Layout of a store folder::

    runs/<key>.npz        arrays of one successful run (+ its metadata as JSON)
    failures/<key>.json   a failed run: its parameter changes, error text and traceback

The key hashes the parameter values (:func:`damperlab.parameter_hash`) together with the
description of what is computed from them (drive, signal, spectral settings, package
version), so a run is reused only when all of them match. Each file is written under a
temporary name and renamed, so an interrupted study never leaves a half-written run; the
temporaries a killed writer leaves are deleted when the store is next opened by a process
that is alone on it (an advisory lock, ``.lock``, tells). A run file that cannot be read back
(truncated by a full disk, copied in part) counts as missing: it is deleted and recomputed.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .._files import remove_stale_temporaries
from ..errors import InputError
from ..parameters import Parameters, parameter_hash
from ._output import json_default, replace_into, write_text

try:
    import fcntl
except ImportError:  # not POSIX: no lock, temporaries left alone
    fcntl = None

_META = "__meta__"


def run_key(parameters: Parameters, computation: Mapping[str, Any]) -> str:
    """Key of one run: a short SHA-256 of the parameter values and of what is computed.

    Parameters
    ----------
    parameters : Parameters
        The parameter set of the run.
    computation : mapping
        JSON-serialisable description of the computation (see ``Response.describe``).

    Returns
    -------
    str
        20 hexadecimal characters.
    """
    return key_from_hash(parameter_hash(parameters), computation)


def key_from_hash(parameter_hash: str, computation: Mapping[str, Any]) -> str:
    """:func:`run_key` from the :func:`damperlab.parameter_hash` of the parameter set."""
    text = json.dumps({"parameters": parameter_hash, "computation": computation},
                      sort_keys=True, default=json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


class StudyStore:
    """A folder holding the finished runs of one or more studies.

    Parameters
    ----------
    root : str or Path
        Folder of the store; created if missing.
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self._runs = self.root / "runs"
        self._failures = self.root / "failures"
        try:
            self._runs.mkdir(parents=True, exist_ok=True)
            self._failures.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"study store {self.root}: cannot create folder ({exc.strerror})") from None
        self._lock = None
        self.removed_temporaries = self._lock_and_clean()
        """Temporaries of killed writers deleted when this store was opened."""

    def _lock_and_clean(self) -> int:
        """Hold a shared lock while open; clean temporaries only if no other process holds one."""
        if fcntl is None:
            return 0
        try:
            self._lock = open(self.root / ".lock", "a")
        except OSError:
            return 0
        removed = 0
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # another study writes to this store now: its temporaries are live
            pass
        else:
            removed = len(remove_stale_temporaries(self._runs)) + len(remove_stale_temporaries(self._failures))
        fcntl.flock(self._lock, fcntl.LOCK_SH)
        return removed

    def close(self) -> None:
        """Release the store's lock (also done when the process ends)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __repr__(self) -> str:
        return f"StudyStore({str(self.root)!r})"

    def __contains__(self, key: str) -> bool:
        return (self._runs / f"{key}.npz").exists()

    def keys(self) -> list[str]:
        """Keys of all successful runs in the store."""
        return sorted(p.stem for p in self._runs.glob("*.npz"))

    def save(self, key: str, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None) -> Path:
        """Persist a successful run (and forget an earlier failure of the same key).

        Parameters
        ----------
        key : str
            Run key (:func:`run_key`).
        arrays : mapping of str → ndarray
            Numeric results of the run, e.g. ``frequency`` [Hz] and ``psd``.
        meta : mapping, optional
            JSON-serialisable description (label, parameter changes, run time [s]).

        Returns
        -------
        Path
            The run file.
        """
        if _META in arrays:
            raise InputError(f"a run may not hold an array named {_META!r}")
        path = self._runs / f"{key}.npz"
        payload = {name: np.asarray(value) for name, value in arrays.items()}
        payload[_META] = np.array(json.dumps(dict(meta or {}), default=json_default))

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as handle:  # a file object: np.savez would append .npz to a name
                np.savez(handle, **payload)

        replace_into(path, write)
        (self._failures / f"{key}.json").unlink(missing_ok=True)
        return path

    def load(self, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Arrays and metadata of a successful run.

        Raises
        ------
        KeyError
            If the store holds no successful run ``key``.
        InputError
            If the run file cannot be read (truncated or corrupt), naming the file.
        """
        path = self._runs / f"{key}.npz"
        if not path.exists():
            raise KeyError(f"no run {key!r} in {self.root}")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files if name != _META}
                meta = json.loads(str(data[_META]))
        except (zipfile.BadZipFile, OSError, ValueError, KeyError, EOFError) as exc:
            raise InputError(f"{path}: run file unreadable ({type(exc).__name__}: {exc})") from None
        return arrays, meta

    def verify(self, key: str) -> bool:
        """True if run ``key`` is in the store and reads back whole; a corrupt file is deleted.

        Reading checks every array's CRC, so a truncated or damaged file is caught here and
        its run can be computed again.
        """
        if key not in self:
            return False
        try:
            self.load(key)
        except InputError:
            (self._runs / f"{key}.npz").unlink(missing_ok=True)
            return False
        return True

    def record_failure(self, key: str, meta: Mapping[str, Any], error: str, traceback: str | None = None) -> Path:
        """Persist a failed run with its description, error text and traceback.

        Parameters
        ----------
        key : str
            Run key.
        meta : mapping
            JSON-serialisable description (label, parameter changes).
        error : str
            ``"ExceptionType: message"``.
        traceback : str, optional
            Formatted traceback from where the run executed.

        Returns
        -------
        Path
            The failure record.
        """
        path = self._failures / f"{key}.json"
        record = {"key": key, **dict(meta), "error": error, "traceback": traceback}
        return write_text(path, json.dumps(record, indent=2, default=json_default) + "\n")

    def failure(self, key: str) -> dict[str, Any] | None:
        """The failure record of ``key``, or None if that run has not failed (or its record is unreadable)."""
        return _read_record(self._failures / f"{key}.json")

    def forget_failure(self, key: str) -> None:
        """Delete the failure record of ``key`` (before the run is tried again)."""
        (self._failures / f"{key}.json").unlink(missing_ok=True)

    def failures(self) -> list[dict[str, Any]]:
        """Every readable failure record in the store."""
        records = (_read_record(p) for p in sorted(self._failures.glob("*.json")))
        return [r for r in records if r is not None]


def _read_record(path: Path) -> dict[str, Any] | None:
    """A JSON failure record, or None if missing or unreadable (a corrupt one is deleted)."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        path.unlink(missing_ok=True)
        return None
    return record if isinstance(record, dict) else None
