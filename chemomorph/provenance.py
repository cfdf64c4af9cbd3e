"""What made a run: package versions and the state of the source, for every meta.json."""
from __future__ import annotations

import functools
import platform
import subprocess
from importlib import metadata
from pathlib import Path

__all__ = ["versions", "git_describe"]


@functools.cache
def _versions(packages: tuple[str, ...]) -> tuple:
    out = [("python", platform.python_version())]
    for pkg in packages:
        try:
            out.append((pkg, metadata.version(pkg)))
        except metadata.PackageNotFoundError:
            out.append((pkg, None))
    return tuple(out)


def versions(packages: tuple[str, ...]) -> dict:
    """Python's version and each installed package's (None where it is not installed)."""
    return dict(_versions(tuple(packages)))


def git_describe(path: Path) -> str | None:
    """`git describe --always --dirty` of the checkout holding `path` (the commit, '-dirty' with
    uncommitted changes), or None outside a git checkout or without git."""
    try:
        r = subprocess.run(["git", "-C", str(path), "describe", "--always", "--dirty", "--abbrev=12"],
                           capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() or None if r.returncode == 0 else None
