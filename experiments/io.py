"""Writing results without ever destroying an earlier one.

Every file an experiment writes goes through :func:`write_bytes` (or its text/figure forms): the content is
written to a temporary file in the same folder and renamed into place, so a crash leaves either the old file
or the new one, never half of one. An existing file is kept unless ``force`` is given.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from iaco_dwa.errors import IacoDwaError

__all__ = ["OutputError", "check_writable", "ensure_dir", "write_bytes", "write_figure", "write_text"]


class OutputError(IacoDwaError):
    """An output path cannot be written, or would overwrite an earlier result without ``--force``."""


def ensure_dir(path: str | Path) -> Path:
    """Create a folder (and its parents) or raise :class:`OutputError` naming it."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{p}: cannot create the output folder ({e.strerror or e})") from None
    if not os.access(p, os.W_OK):
        raise OutputError(f"{p}: the output folder is not writable")
    return p


def check_writable(path: str | Path, force: bool = False) -> Path:
    """Raise :class:`OutputError` unless ``path`` may be written now (before any work is done)."""
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"{p}: is a folder, not a file")
    if p.exists() and not force:
        raise OutputError(f"{p}: exists already (pass --force to overwrite it)")
    folder = ensure_dir(p.parent if str(p.parent) else Path("."))
    # os.access says yes to root everywhere (and to folders on read-only or virtual file systems such as
    # /proc): try to create a file there, the way write_bytes will
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".probe", dir=folder)
    except OSError as e:
        raise OutputError(f"{p}: cannot write in {folder} ({e.strerror or e})") from None
    os.close(fd)
    Path(tmp).unlink(missing_ok=True)
    return p


def write_bytes(path: str | Path, data: bytes, force: bool = True) -> Path:
    """Atomically write ``data`` to ``path`` (temporary file + rename)."""
    p = Path(path)
    if p.exists() and not force:
        raise OutputError(f"{p}: exists already (pass --force to overwrite it)")
    folder = ensure_dir(p.parent if str(p.parent) else Path("."))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise OutputError(f"{p}: cannot write in {folder} ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; results are for everyone to read
        os.replace(tmp, p)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"{p}: cannot write the file ({e.strerror or e})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_text(path: str | Path, text: str, force: bool = True) -> Path:
    """Atomically write UTF-8 text."""
    return write_bytes(path, text.encode("utf-8"), force=force)


def write_figure(path: str | Path, fig: Any, force: bool = True, dpi: int = 120) -> Path:
    """Atomically save a matplotlib figure as PNG and close it."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return write_bytes(path, buf.getvalue(), force=force)
