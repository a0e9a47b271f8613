"""Atomic file writes: a file is written to a temporary name beside its
destination and renamed, so an interrupted run never leaves a half-written
file under the final name."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

from lvhinf.errors import InputError

__all__ = ["atomic_write_text", "atomic_write", "atomic_open", "check_writable", "json_safe", "read_toml",
           "staged_outputs"]


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Read once at import (setting it is process-wide, so not done per write).
_UMASK = _read_umask()


@contextmanager
def _temporary_beside(path: Path):
    """A temporary name in ``path``'s folder, renamed to ``path`` if the block
    succeeds and removed if it fails (or is interrupted)."""
    if path.is_dir():
        raise InputError(f"cannot write {path}: a folder of that name is in the way; remove it or choose another "
                         "output folder")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:100]}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it private; a result file gets the usual mode
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise InputError(f"cannot write {path}: {exc.strerror}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path: Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` on a temporary file in ``path``'s folder, then rename it to ``path``."""
    path = Path(path)
    with _temporary_beside(path) as tmp:
        write(tmp)
    return path


@contextmanager
def atomic_open(path, *, newline: str | None = None):
    """``with atomic_open(path) as handle:`` a UTF-8 text file written to a
    temporary name and renamed to ``path`` when the block ends without error."""
    with _temporary_beside(Path(path)) as tmp, tmp.open("w", encoding="utf-8", newline=newline) as handle:
        yield handle


@contextmanager
def staged_outputs(folder):
    """``with staged_outputs(folder) as stage:`` the files of one result
    written into ``stage`` (a hidden folder inside ``folder``) appear in
    ``folder`` together when the block succeeds; if it fails or is
    interrupted, none of them does (a flight's CSV and JSON never stand
    without the figure that failed)."""
    import shutil

    folder = Path(folder)
    try:
        stage = Path(tempfile.mkdtemp(prefix=".partial-", dir=folder))
    except OSError as exc:
        raise InputError(f"cannot write in {folder}: {exc.strerror}") from None
    try:
        yield stage
        for item in sorted(stage.iterdir()):
            if (folder / item.name).is_dir():
                raise InputError(f"cannot write {folder / item.name}: a folder of that name is in the way; remove "
                                 "it or choose another output folder")
        for item in sorted(stage.iterdir()):
            os.replace(item, folder / item.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def check_writable(folder: Path, option: str = "--out") -> None:
    """Raise InputError now, before any work, if files cannot be created in ``folder``."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".lvhinf-write-check.", dir=folder)
    except OSError as exc:
        raise InputError(f"{option} {folder}: cannot write there ({exc.strerror})") from None
    os.close(fd)
    os.unlink(tmp)


def json_safe(value):
    """Strict JSON: NaN and ±inf become null (a margin that does not exist, an
    unstable loop's norm); numpy scalars and arrays become numbers and lists."""
    import math

    import numpy as np

    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def read_toml(path, what: str) -> tuple[Path, dict]:
    """(path, document) of a TOML input file (UTF-8, a byte-order mark
    accepted); every way it can fail is an InputError naming the file and,
    where it has one, the byte or line. ``what``: "dispersion file", ..."""
    import tomllib

    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise InputError(f"{what}: a TOML file path; got {path!r:.40}")
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    try:
        return path, tomllib.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: byte {exc.start} is not UTF-8 (the file must be UTF-8 text)") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"{path}: the TOML is nested too deeply") from None
