"""Keep Numba's on-disk cache (``cache=True``) in step with the package's source.

Numba invalidates a cached function when the file that defines it changes, but not when a jitted
function it calls from another file changes (a documented limitation of its cache), so after an
update the jitted driver of ``stepper.py`` would go on running the old fluid kernel of
``_d3q19_kernels.py``.  ``clear_stale()``, called before the first compilation, hashes every
source file of the package and, when the hash differs from the one recorded at the last check,
removes the package's cache index files (``__pycache__/*.nbi``; Numba then recompiles and
rewrites them) and records the new hash.
"""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
STAMP = "fullsim-source.sha256"   # in PACKAGE/__pycache__


def source_hash(root: Path) -> str:
    """SHA-256 over the relative paths and contents of every .py file under root."""
    h = hashlib.sha256()
    for p in sorted(Path(root).rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


@functools.cache
def package_hash() -> str:
    """source_hash of the fullsim package, taken once per process: the source this process compiles."""
    return source_hash(PACKAGE)


def clear_stale_in(root: Path, now: str | None = None) -> int:
    """Remove root's Numba cache index files if its source (hash `now`, computed when not given)
    changed since the last call; the number removed.  Missing files are fine (another process may
    clear at the same time)."""
    root = Path(root)
    stamp = root / "__pycache__" / STAMP
    now = source_hash(root) if now is None else now
    try:
        if stamp.read_text() == now:
            return 0
    except OSError:
        pass
    removed = 0
    for p in root.rglob("__pycache__/*.nbi"):
        try:
            p.unlink()
            removed += 1
        except FileNotFoundError:
            pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(now)
        os.replace(tmp, stamp)
    except OSError:   # a read-only install: nothing cached there to go stale either
        pass
    return removed


@functools.cache
def clear_stale() -> int:
    """clear_stale_in(the fullsim package), once per process."""
    return clear_stale_in(PACKAGE, package_hash())
