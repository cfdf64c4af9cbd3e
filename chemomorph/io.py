"""Atomic writers: a killed run never leaves half a file behind (write a temporary file in
the same folder, then os.replace, which is atomic on POSIX file systems)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["write_text_atomic", "savez_atomic"]


def _replace_with(path, mode: str, write) -> Path:
    """write(fh) into a temporary file beside path, then rename it over path; on any failure
    the temporary file is removed and path keeps its old content."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, mode) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_text_atomic(path, text: str) -> Path:
    return _replace_with(path, "w", lambda fh: fh.write(text))


def savez_atomic(path, compressed: bool = False, **arrays) -> Path:
    """np.savez (or savez_compressed) of arrays to path, atomically (through a file object:
    numpy would append ".npz" to a bare temporary name)."""
    return _replace_with(path, "wb", lambda fh: (np.savez_compressed if compressed else np.savez)(fh, **arrays))


def check_out_dir(path, option: str = "--out") -> Path | None:
    """path as a results folder, checked before any work: None stays None, a folder or a missing path is
    fine (it is created when written), an existing file is refused by name (ValueError)."""
    if path is None:
        return None
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path} is a file: give a folder (it is made if it does not exist)")
    return path
