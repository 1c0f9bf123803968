"""The study store: every finished run on disk, keyed by what produced it, so a study resumes.

Layout of a store folder::

    runs/<key>.npz        arrays of one successful run (+ its metadata as JSON)
    failures/<key>.json   a failed run: its parameter changes, error text and traceback

The key hashes the parameter values (:func:`damperlab.parameter_hash`) together with the
description of what is computed from them (drive, signal, spectral settings, package
version), so a run is reused only when all of them match. Each file is written under a
temporary name and renamed, so an interrupted study never leaves a half-written run.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import InputError
from ..parameters import Parameters, parameter_hash
from ._output import json_default, replace_into, write_text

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
    text = json.dumps({"parameters": parameter_hash(parameters), "computation": computation},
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
        """
        path = self._runs / f"{key}.npz"
        if not path.exists():
            raise KeyError(f"no run {key!r} in {self.root}")
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files if name != _META}
            meta = json.loads(str(data[_META]))
        return arrays, meta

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
        """The failure record of ``key``, or None if that run has not failed."""
        path = self._failures / f"{key}.json"
        return json.loads(path.read_text()) if path.exists() else None

    def failures(self) -> list[dict[str, Any]]:
        """Every failure record in the store."""
        return [json.loads(p.read_text()) for p in sorted(self._failures.glob("*.json"))]
