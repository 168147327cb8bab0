"""The measurements a fit compares with: a ``measured.csv`` or a directory of recordings.

A ``measured.csv`` is the table ``bunker preprocess`` writes: ``t`` [s] and any subset of the signal
columns (:mod:`bunker.columns`). A directory holding a ``measured.csv`` is read as that file; any other
directory is a directory of recordings, preprocessed as the pipeline does
(:func:`bunker.steps.config.measured_spec` picks the recordings and the directory's ``preprocess.yaml``,
:func:`bunker.steps.inputs.preprocess_experiment` writes ``measured.csv`` into a temporary directory).
"""

from __future__ import annotations

import hashlib
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.errors import DataError

__all__ = ["Measurement", "load_measurement"]


@dataclass(frozen=True)
class Measurement:
    """One experiment's measurement, on the scoring grid.

    Attributes:
        experiment: the experiment it belongs to.
        source: the file or directory it was read from.
        table: ``t`` [s] on the grid ``k dt`` inside the measured span (t >= 0) and the fitted signals
            (measured values, NaN where the recording has a gap).
        signals: the fitted signals (columns of ``table`` besides ``t``).
        sha256: SHA-256 of the ``measured.csv`` read (part of the cache key).
        dt: grid spacing [s].
    """

    experiment: str
    source: str
    table: pd.DataFrame
    signals: tuple[str, ...]
    sha256: str
    dt: float

    @property
    def t_end(self) -> float:
        """Last grid time [s] (the simulated window ends here)."""
        return float(self.table["t"].iloc[-1])


def _read_csv(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise DataError(f"{path}: cannot read the measurement ({type(exc).__name__}: {exc})") from None


def _measured_csv(source: Path, work: Path) -> Path:
    """The measured.csv of ``source`` (a file, a directory with one, or recordings to preprocess)."""
    if not source.exists():
        raise DataError(f"--measured {source}: no such file or directory")
    if source.is_file():
        return source
    if (source / "measured.csv").is_file():
        return source / "measured.csv"
    from bunker.steps.config import measured_spec
    from bunker.steps.inputs import preprocess_experiment

    spec = measured_spec({"data": {"measured_dir": str(source.parent)}}, source.name)
    if spec is None:
        raise DataError(f"--measured {source}: neither a measured.csv nor a directory with recordings")
    from bunker.errors import data_errors

    with data_errors():
        preprocess_experiment(spec["sources"], work, spec["options"])
    return work / "measured.csv"


def load_measurement(
    experiment: str, source: str | Path, signals: Sequence[str] | None, dt: float = 0.02
) -> Measurement:
    """Read an experiment's measurement and put it on the scoring grid.

    Args:
        experiment: the experiment name.
        source: a ``measured.csv``, a directory holding one, or a directory of recordings.
        signals: signals to fit; None: those of the experiment's published TIC
            (:func:`bunker.steps.metrics.paper_signals`) that the measurement has.
        dt: grid spacing [s] (that of scoring, :func:`bunker.metrics.align_on_common_time`).

    Raises:
        DataError: unreadable file, no ``t`` column, a time axis that is not increasing, no sample at
            t >= 0, a requested signal missing or NaN everywhere (naming the file, the signals and the
            columns it has), no signal left to fit.
    """
    from bunker.columns import COLUMNS
    from bunker.metrics import align_on_common_time
    from bunker.steps.metrics import paper_signals

    source = Path(source)
    with tempfile.TemporaryDirectory(prefix="bunker_calibrate_") as tmp:
        csv = _measured_csv(source, Path(tmp))
        raw_bytes = csv.read_bytes()
        df = _read_csv(csv)
    where = str(csv) if csv.parent == source or csv == source else f"{source} (preprocessed)"
    if "t" not in df:
        raise DataError(f"{where}: no time column 't'; columns: {list(df.columns)}")
    if signals:
        unknown = [s for s in signals if s not in COLUMNS or s == "t"]
        if unknown:
            raise DataError(f"signals {unknown} are not signal columns (bunker/columns.py)")
        want = list(signals)
        missing = [s for s in want if s not in df or not np.isfinite(df[s].to_numpy(float)).any()]
        if missing:
            have = [c for c in df.columns if c != "t"]
            raise DataError(
                f"{where}: the measurement lacks the signal(s) {missing} to fit (or they are all NaN); "
                f"it has: {have}"
            )
    else:
        cand = paper_signals(experiment)
        want = [s for s in cand if s in df and np.isfinite(df[s].to_numpy(float)).any()]
        if not want:
            raise DataError(
                f"{where}: none of {experiment}'s scored signals {cand} is measured; "
                f"columns: {list(df.columns)} (choose with --signals)"
            )
    df = df[df["t"] >= -1e-9]
    if len(df) < 2:
        raise DataError(f"{where}: fewer than 2 samples at t >= 0 s")
    try:
        _, grid = align_on_common_time(df, df, want, dt)
    except (KeyError, ValueError) as exc:
        raise DataError(f"{where}: {exc}") from None
    return Measurement(
        experiment=experiment,
        source=str(source),
        table=grid.reset_index(drop=True),
        signals=tuple(want),
        sha256=hashlib.sha256(raw_bytes).hexdigest(),
        dt=float(dt),
    )
