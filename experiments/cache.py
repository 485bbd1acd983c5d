"""On-disk cache of synthesized H-infinity controllers, keyed by the SHA-256 of the weights file.

Synthesis is the slow step of ``semiactive reproduce`` (the quarter car takes
about a second, the 6-axle vehicle about half a minute on 2 cores), and its
result depends only on the weights file (which holds the solver options) and
the synthesis code. :class:`ControllerCache` keeps one controller per weights
file: ``<directory>/<sha256>.json`` (a :mod:`synthesis.export` record, which
embeds the weights text and its hash) and ``<sha256>.certificate.json`` (the
certificate figures a report prints: gamma_opt, stability margin, fastest
pole, solve time). Editing the weights file by one byte changes its hash, so a
stale controller is never used; after changing the synthesis *code*, clear the
cache or pass ``use_cache=False`` (``semiactive reproduce --no-cache``).

Location: ``cache_directory()`` = ``$SEMIACTIVE_CACHE_DIR/controllers`` if the
environment variable is set, else ``~/.cache/semiactive/controllers`` (the
compiled simulations of the harness live beside it in ``.../casadi``).
Entries are written atomically, so concurrent runs never read a partial file;
an unreadable or inconsistent entry is reported as a miss and rewritten.

Every entry carries checksums of its own content: the side file records the
SHA-256 of the controller file's bytes and a SHA-256 of its own fields. An
entry whose controller file or side file was edited (valid JSON, weights hash
intact, but K's matrices scaled or sign-flipped) fails the check and is
synthesized again, never used. A cache location that cannot be read or
written (a regular file where the folder should be, no permission) is skipped
with a :class:`CacheWarning`; the controller is synthesized and the run goes
on.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from experiments.results import atomic_write_bytes
from synthesis.export import ControllerRecord, load_controller, save_controller

__all__ = ["CACHE_ENVIRONMENT_VARIABLE", "CacheWarning", "CachedController", "ControllerCache",
           "cache_directory", "certificate_summary"]

#: Environment variable naming the cache root (shared with the harness's compiled simulations).
CACHE_ENVIRONMENT_VARIABLE = "SEMIACTIVE_CACHE_DIR"

#: Version of the certificate side file (bump when its fields change: old entries become misses).
#: 2: the side file holds checksums of the controller file and of itself.
_SIDE_FILE_VERSION = 2


class CacheWarning(UserWarning):
    """The controller cache could not be used (the run goes on without it)."""


def _side_checksum(document: dict[str, Any]) -> str:
    """SHA-256 of a side file's fields other than ``checksum`` (canonical JSON)."""
    fields = {key: value for key, value in document.items() if key != "checksum"}
    return hashlib.sha256(json.dumps(fields, sort_keys=True, allow_nan=False).encode()).hexdigest()


def cache_directory() -> Path:
    """Where controllers are cached: ``$SEMIACTIVE_CACHE_DIR/controllers`` or ``~/.cache/semiactive/controllers``."""
    root = os.environ.get(CACHE_ENVIRONMENT_VARIABLE) or os.path.join(os.path.expanduser("~"), ".cache",
                                                                     "semiactive")
    return Path(root) / "controllers"


def certificate_summary(design: Any) -> dict[str, Any]:
    """Numbers of a :class:`synthesis.Design` a report prints (JSON-serializable, finite floats or None)."""
    result = design.result
    certificate = getattr(result, "certificate", None)

    def number(value: Any) -> float | None:
        try:
            value = float(value)
        except (TypeError, ValueError):
            return None
        return value if np.isfinite(value) else None

    return {
        "gamma": number(design.gamma),
        "gamma_opt": number(getattr(result, "gamma_opt", None)),
        "certified_norm": number(design.certified_norm),
        "certified": bool(getattr(certificate, "certified", False)),
        "stability_margin": number(getattr(certificate, "stability_margin", None)),
        "fastest_pole": number(getattr(certificate, "fastest_pole", None)),
        "peak_frequency": number(getattr(certificate, "peak_frequency", None)),
        "norm_hamiltonian": number(getattr(certificate, "norm_hamiltonian", None)),
        "certificate": certificate.summary() if certificate is not None else "",
        "status": str(getattr(result, "status", "")),
        "method": str(getattr(result, "method", "")),
        "structure": str(getattr(design.spec, "structure", "full")),
        "controller_order": int(design.K.nstates),
        "generalized_plant_order": int(design.generalized_plant.P.nstates),
        "synthesis_seconds": number(design.elapsed),
    }


@dataclass(frozen=True)
class CachedController:
    """A controller for one weights file, from the cache or freshly synthesized.

    Attributes
    ----------
    record : ControllerRecord
        The controller (with gamma, certified norm, weights text and hash, c_nom).
    summary : dict
        :func:`certificate_summary` of its design.
    weights_path : Path
        The weights file.
    weights_sha256 : str
        SHA-256 of the file's bytes (the cache key).
    hit : bool
        True if read from the cache.
    seconds : float
        Time to obtain it [s] (synthesis, or reading the cache).
    entry : Path or None
        The cache file (None when the cache is disabled).
    """

    record: ControllerRecord
    summary: dict[str, Any]
    weights_path: Path
    weights_sha256: str
    hit: bool
    seconds: float
    entry: Path | None = None
    problems: tuple[str, ...] = field(default=())


@functools.lru_cache(maxsize=1)
def synthesis_fingerprint() -> str:
    """SHA-256 of what decides a synthesized controller besides the weights file.

    The source of the ``synthesis`` package and of ``controllers/hinf.py``
    (``record_from_design``), and the versions of the numerical libraries the
    LMI solve goes through. Part of every cache entry's name.
    """
    import importlib.metadata

    import controllers.hinf
    import synthesis

    digest = hashlib.sha256()
    sources = sorted(Path(synthesis.__file__).parent.glob("*.py")) + [Path(controllers.hinf.__file__)]
    for source in sources:
        digest.update(source.name.encode() + b"\0" + source.read_bytes() + b"\0")
    for library in ("cvxpy", "clarabel", "numpy", "scipy", "control", "slycot"):
        try:
            version = importlib.metadata.version(library)
        except importlib.metadata.PackageNotFoundError:
            version = "absent"
        digest.update(f"{library}={version}\0".encode())
    return digest.hexdigest()


class ControllerCache:
    """Synthesize a weights file once, then read the controller back by the file's hash.

    Parameters
    ----------
    directory : str, Path or None
        Cache folder (created when first written); default :func:`cache_directory`.
    enabled : bool
        False: always synthesize and never read or write the folder.
    """

    def __init__(self, directory: str | os.PathLike | None = None, *, enabled: bool = True) -> None:
        if not isinstance(enabled, bool):
            raise ValueError(f"enabled must be True or False, got {enabled!r}")
        self.directory = Path(directory) if directory is not None else cache_directory()
        self.enabled = enabled

    def paths(self, digest: str) -> tuple[Path, Path]:
        """The controller file and certificate side file of a weights hash.

        The names also carry :func:`synthesis_fingerprint`, so a controller
        synthesized by another version of the synthesis code (or of cvxpy,
        Clarabel, NumPy, SciPy) is never taken for this version's.
        """
        stem = f"{digest}.{synthesis_fingerprint()[:16]}"
        return self.directory / f"{stem}.json", self.directory / f"{stem}.certificate.json"

    def get(self, weights_path: str | os.PathLike, *, log: Callable[[str], None] | None = None) -> CachedController:
        """The controller of ``weights_path``: cached if present and consistent, else synthesized (and stored).

        Raises
        ------
        ValueError
            Unreadable or invalid weights file (the message names the field).
        synthesis.SynthesisError
            The synthesis or its certificate failed.
        """
        path = Path(weights_path)
        try:
            data = path.read_bytes()
        except OSError as error:
            raise ValueError(f"weights file {str(path)!r}: {error.strerror or error}") from None
        digest = hashlib.sha256(data).hexdigest()
        start = time.perf_counter()
        problems: list[str] = []
        if self.enabled:
            entry, side = self.paths(digest)
            try:
                present = entry.exists()
            except OSError as error:  # e.g. permission denied on the folder
                present = False
                self._skip(f"cannot look into {self.directory}: {error.strerror or error}", log)
            if present:
                cached = self._read(entry, side, digest, problems)
                if cached is not None:
                    record, summary = cached
                    return CachedController(record, summary, path, digest, True, time.perf_counter() - start,
                                            entry, tuple(problems))
                if log is not None:
                    log(f"cache entry {entry} is unusable ({'; '.join(problems)}); synthesizing again")
        from controllers.hinf import record_from_design
        from synthesis.design import synthesize

        if log is not None:
            log(f"synthesizing {path.name} (sha256 {digest[:12]}...)")
        design = synthesize(path)
        record = record_from_design(design)
        summary = certificate_summary(design)
        entry = None
        if self.enabled:
            entry, side = self.paths(digest)
            try:
                self.directory.mkdir(parents=True, exist_ok=True)
                save_controller(entry, record)
                side_document = {"version": _SIDE_FILE_VERSION, "weights_sha256": digest,
                                 "controller_sha256": hashlib.sha256(entry.read_bytes()).hexdigest(), **summary}
                side_document["checksum"] = _side_checksum(side_document)
                atomic_write_bytes(side, (json.dumps(side_document, indent=2, allow_nan=False) + "\n").encode())
            except OSError as error:
                self._skip(f"cannot write to {self.directory} ({error.strerror or error})", log)
                entry = None
        return CachedController(record, summary, path, digest, False, time.perf_counter() - start, entry,
                                tuple(problems))

    def _skip(self, reason: str, log: Callable[[str], None] | None) -> None:
        message = f"controller cache skipped: {reason}; set ${CACHE_ENVIRONMENT_VARIABLE} or --cache-dir to a " \
                  f"writable folder"
        warnings.warn(message, CacheWarning, stacklevel=3)
        if log is not None:
            log(message)

    @staticmethod
    def _read(entry: Path, side: Path, digest: str, problems: list[str]) -> tuple[ControllerRecord, dict] | None:
        try:
            entry_bytes = entry.read_bytes()
            summary = json.loads(side.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            problems.append(f"cannot read it: {error}")
            return None
        if not isinstance(summary, dict) or summary.get("version") != _SIDE_FILE_VERSION \
                or summary.get("weights_sha256") != digest:
            problems.append("certificate side file has another version or hash")
            return None
        if summary.get("checksum") != _side_checksum(summary):
            problems.append("certificate side file does not match its checksum (edited?)")
            return None
        if summary.get("controller_sha256") != hashlib.sha256(entry_bytes).hexdigest():
            problems.append("controller file does not match the checksum recorded when it was synthesized "
                            "(edited?)")
            return None
        try:
            record = load_controller(entry)
        except ValueError as error:
            problems.append(str(error))
            return None
        if record.weights_sha256 != digest:
            problems.append(f"its weights_sha256 {record.weights_sha256} is not the file's {digest}")
            return None
        summary = {key: value for key, value in summary.items()
                   if key not in ("version", "weights_sha256", "controller_sha256", "checksum")}
        return record, summary
