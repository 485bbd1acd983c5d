"""Running a study in resumable chunks, serially or on ``dask.distributed``.

A chunk is ``chunk_size`` consecutive scenarios times every controller,
simulated by one :func:`experiments.harness.simulate_metrics` call. Finished
chunks are kept as ``chunk_NNNNN.csv`` in a work folder (written atomically,
one file per chunk), next to ``study.json`` holding the study's fingerprint;
a rerun of the same study skips them, a different study refuses the folder.

Dask: every chunk is one task (``client.map``), evaluated in the worker by
:func:`run_chunk` from the study's JSON, so any ``dask.distributed``
scheduler runs it -- a ``LocalCluster`` started here (``"local:N"``: N
single-threaded worker processes) or the address of a running scheduler.
The driver writes the chunk files as tasks finish, so resuming works the
same way. Chunk sizes of ~20 quarter-car scenarios x 5 controllers are
seconds of work per task (Dask's advice: tasks well above its ~1 ms
overhead, ideally >= 1 s).
"""

from __future__ import annotations

import csv
import functools
import io
import json
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from experiments.harness import simulate_metrics
from experiments.montecarlo.scenarios import build_objects, draw_scenario, scenario_cases
from experiments.montecarlo.study import StudyConfig
from experiments.results import atomic_write_bytes

#: Name of the study fingerprint file in the work folder.
FINGERPRINT_FILE = "study.json"


def chunk_ranges(study: StudyConfig) -> list[range]:
    """Scenario indices of every chunk."""
    size, count = study.chunk_size, study.roads.count
    return [range(start, min(start + size, count)) for start in range(0, count, size)]


@functools.lru_cache(maxsize=4)
def _study_objects(study_json: str) -> tuple[StudyConfig, Any]:
    """The study and its built objects, once per process (Dask workers reuse them across tasks)."""
    study = StudyConfig.model_validate_json(study_json)
    return study, build_objects(study)


def run_chunk(study_json: str, chunk: int, *, threads: int = 1, jit: bool | None = None) -> list[dict[str, Any]]:
    """Rows (one per case: scenario columns, ``controller``, metrics) of chunk number ``chunk``.

    A pure function of its arguments: the same chunk gives the same rows on
    any machine, process or worker.
    """
    study, objects = _study_objects(study_json)
    scenarios = [draw_scenario(study, index) for index in chunk_ranges(study)[chunk]]
    cases, columns = [], []
    for scenario in scenarios:
        for case, (label, _) in zip(scenario_cases(study, objects, scenario), objects.controllers):
            cases.append(case)
            columns.append({**scenario.columns(), "controller": label})
    metrics = simulate_metrics(cases, threads=threads, jit=jit)
    return [{**row, **values} for row, values in zip(columns, metrics)]


def rows_to_csv(rows: list[dict[str, Any]]) -> bytes:
    """Rows as CSV (``repr``-exact floats: a resumed study reads back the same numbers)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: repr(value) if isinstance(value, float) else value for key, value in row.items()})
    return buffer.getvalue().encode()


def rows_from_csv(data: str) -> list[dict[str, Any]]:
    """Inverse of :func:`rows_to_csv` (numbers parsed back; text columns kept)."""
    rows = []
    for row in csv.DictReader(io.StringIO(data)):
        parsed = {}
        for key, value in row.items():
            if key in ("controller", "iso_class"):
                parsed[key] = value
            elif key in ("scenario", "road_seed", "noise_seed"):
                parsed[key] = int(value)
            else:
                parsed[key] = float(value)
        rows.append(parsed)
    return rows


class WorkFolder:
    """The finished chunks of one study (see the module docstring)."""

    def __init__(self, path: str | Path, study: StudyConfig) -> None:
        self.path = Path(path)
        self.fingerprint = study.fingerprint()
        marker = self.path / FINGERPRINT_FILE
        if marker.exists():
            recorded = json.loads(marker.read_text()).get("fingerprint")
            if recorded != self.fingerprint:
                raise ValueError(f"{self.path} holds the partial run of a different study (fingerprint "
                                 f"{str(recorded)[:12]}..., this study {self.fingerprint[:12]}...): remove it "
                                 f"or choose another output folder")
        else:
            self.path.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(marker, json.dumps({"study": study.name, "fingerprint": self.fingerprint}).encode())

    def chunk_path(self, chunk: int) -> Path:
        return self.path / f"chunk_{chunk:05d}.csv"

    def finished(self) -> set[int]:
        return {int(p.stem.split("_")[1]) for p in self.path.glob("chunk_*.csv")}

    def save(self, chunk: int, rows: list[dict[str, Any]]) -> None:
        atomic_write_bytes(self.chunk_path(chunk), rows_to_csv(rows))

    def load(self, chunk: int) -> list[dict[str, Any]]:
        return rows_from_csv(self.chunk_path(chunk).read_text())


def run_chunks(study: StudyConfig, work: WorkFolder, *, scheduler: str | None = None, threads: int = 1,
               jit: bool | None = None, progress: Callable[[int], None] | None = None,
               log: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Run the chunks not finished yet (serially, or on Dask), then return every row in scenario order.

    Parameters
    ----------
    scheduler : str or None
        None: this process. ``"local"`` / ``"local:N"``: a ``dask.distributed.LocalCluster``
        of N single-threaded worker processes (default 2). Anything else: the
        address of a running Dask scheduler (``tcp://host:8786``).
    threads : int
        Threads per simulation batch (serial runs; Dask workers use 1).
    progress : callable or None
        Called with the number of cases finished so far (resumed ones included).
    """
    study_json = study.model_dump_json()
    chunks = chunk_ranges(study)
    per_case = len(study.controllers)
    done = work.finished() & set(range(len(chunks)))
    todo = [i for i in range(len(chunks)) if i not in done]
    finished_cases = sum(len(chunks[i]) for i in done) * per_case
    if log is not None and done:
        log(f"resuming: {len(done)} of {len(chunks)} chunks already finished in {work.path}")
    if progress is not None:
        progress(finished_cases)
    if scheduler is None:
        for i in todo:
            work.save(i, run_chunk(study_json, i, threads=threads, jit=jit))
            finished_cases += len(chunks[i]) * per_case
            if progress is not None:
                progress(finished_cases)
    elif todo:
        for i, rows in _dask_chunks(study_json, todo, scheduler, jit, log):
            work.save(i, rows)
            finished_cases += len(chunks[i]) * per_case
            if progress is not None:
                progress(finished_cases)
    rows: list[dict[str, Any]] = []
    for i in range(len(chunks)):
        rows.extend(work.load(i))
    return rows


def _dask_chunks(study_json: str, todo: list[int], scheduler: str, jit: bool | None,
                 log: Callable[[str], None] | None) -> Iterable[tuple[int, list[dict[str, Any]]]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - dask is a test dependency
        raise ValueError("scheduler: dask.distributed is not installed (pip install 'dask[distributed]')") from None
    cluster = None
    if scheduler == "local" or scheduler.startswith("local:"):
        text = scheduler.partition(":")[2] or "2"
        if not text.isdigit() or int(text) < 1:
            raise ValueError(f"scheduler: 'local:N' needs a whole number of workers >= 1, got {scheduler!r}")
        cluster = LocalCluster(n_workers=int(text), threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        if log is not None:
            log(f"dask: {len(todo)} chunk task(s) on {client.scheduler.address} "
                f"({len(client.scheduler_info()['workers'])} worker(s))")
        futures = {client.submit(run_chunk, study_json, i, threads=1, jit=jit, pure=False, key=f"chunk-{i}-"
                                 f"{abs(hash(study_json)) % 10**8}"): i for i in todo}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

