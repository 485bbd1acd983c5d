"""Monte-Carlo robustness studies: controllers x random roads x vehicle variants.

>>> from experiments.montecarlo import montecarlo, load_study
>>> output = montecarlo(load_study("study.yaml"), "out/")          # doctest: +SKIP

Modules: :mod:`~experiments.montecarlo.study` (the YAML schema),
:mod:`~experiments.montecarlo.scenarios` (draws with common random numbers,
the cases), :mod:`~experiments.montecarlo.runner` (resumable chunks, serial
or ``dask.distributed``), :mod:`~experiments.montecarlo.analysis`
(distributions, P(A beats B) with confidence intervals),
:mod:`~experiments.montecarlo.outputs` (tables, results.json, plots, report).
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.montecarlo.study import StudyConfig, load_study, validate_study

#: Suffix of the work folder that keeps finished chunks beside the output folder until the study is done.
WORK_SUFFIX = ".partial"


@dataclass(frozen=True)
class MonteCarloOutput:
    """A finished study.

    Attributes
    ----------
    directory : Path
        The output folder.
    rows : list of dict
        One row per case (scenario columns, ``controller``, metrics), scenario order.
    wall_seconds : float
        Wall time of this call [s] (resumed chunks cost nothing).
    """

    directory: Path
    rows: list[dict[str, Any]]
    wall_seconds: float


def work_folder_of(directory: str | os.PathLike) -> Path:
    """Where the finished chunks of a study writing to ``directory`` are kept (``DIR.partial``)."""
    directory = Path(directory)
    return directory.parent / (directory.name + WORK_SUFFIX)


def montecarlo(study: StudyConfig | str | os.PathLike, output: str | os.PathLike, *, scheduler: str | None = None,
               threads: int = 1, jit: bool | None = None, progress: bool | None = None,
               log: Callable[[str], None] | None = None, parquet: bool = False) -> MonteCarloOutput:
    """Run a study and write its output folder.

    Parameters
    ----------
    study : StudyConfig or path
        The study, or its YAML file.
    output : path
        Output folder; written as a whole once every chunk is done (assembled
        under a temporary name, then renamed). Finished chunks are kept in
        ``output + ".partial"`` meanwhile: a rerun after an interruption
        resumes there; the folder is removed at the end.
    scheduler : str or None
        None (this process), ``"local:N"`` (a Dask ``LocalCluster`` of N
        worker processes) or a Dask scheduler address.
    threads : int
        Simulation threads in this process (ignored on Dask).
    jit : bool or None
        Compile simulations to C (None: if a C compiler is available).
    progress : bool or None
        Progress bar on stderr (None: only when stderr is a terminal).
    parquet : bool
        Also write the per-case table as ``cases.parquet`` (needs pyarrow; checked before the study runs).
    """
    from experiments.commands.run import write_output
    from experiments.montecarlo.outputs import PLOTS_FOLDER, build_files, require_pyarrow
    from experiments.montecarlo.runner import WorkFolder, run_chunks

    if not isinstance(study, StudyConfig):
        study = load_study(study)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    if parquet:
        require_pyarrow()
    output = Path(output)
    if output.exists() and not output.is_dir():
        raise ValueError(f"output {str(output)!r} exists and is not a folder")
    start = time.perf_counter()
    work = WorkFolder(work_folder_of(output), study)
    total = study.roads.count * len(study.controllers)
    bar = _progress_bar(total, progress)
    try:
        rows = run_chunks(study, work, scheduler=scheduler, threads=threads, jit=jit,
                          progress=(lambda n: bar.update(n - bar.n)) if bar is not None else None, log=log)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    timing = {"wall_seconds": wall, "cases": total, "scheduler": scheduler or "serial", "threads": threads}
    files = build_files(study, rows, timing=timing, parquet=parquet)
    write_output(output, files, replace_folders=(PLOTS_FOLDER,))
    shutil.rmtree(work.path, ignore_errors=True)
    return MonteCarloOutput(directory=output, rows=rows, wall_seconds=wall)


def _progress_bar(total: int, enabled: bool | None) -> Any:
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="case", desc="montecarlo", file=sys.stderr)


__all__ = ["MonteCarloOutput", "StudyConfig", "load_study", "montecarlo", "validate_study", "work_folder_of"]
