"""Writing results without ever destroying an earlier one.

Every file an experiment writes goes through :func:`write_bytes` (or its text/figure forms): the content is
written to a temporary file in the same folder and renamed into place, so a crash leaves either the old file
or the new one, never half of one. An existing file is kept unless ``force`` is given. What is not a regular
file (a folder, a device node, a FIFO, a socket) is never replaced, with ``force`` or without, and two outputs
of one command that resolve to the same file (the same name, a relative and an absolute path, a symlink) are
refused before any work is done (:func:`check_outputs`).

The writers that stream into a file (the MCAP log, :class:`sim.log.EpisodeLog`; the mp4,
:class:`sim.render.VideoRecorder`) follow the same rule with a temporary name of their own beside the target
(:func:`partial_path`: ``run.mcap`` -> ``.run.partial.mcap``), renamed into place when they finish.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from iaco_dwa.errors import IacoDwaError

__all__ = [
    "OutputError",
    "check_outputs",
    "check_regular",
    "check_writable",
    "ensure_dir",
    "partial_path",
    "write_bytes",
    "write_figure",
    "write_text",
]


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


def partial_path(path: str | Path) -> Path:
    """The temporary name a streaming writer uses beside ``path`` until it finishes: ``.STEM.partial.SUFFIX``.

    ``runs/a/run.mcap`` -> ``runs/a/.run.partial.mcap``; ``v.mp4`` -> ``.v.partial.mp4``. A hidden name with
    the real suffix, so a crash leaves the earlier file untouched and the cut one where ``inspect --recover``
    (or ffmpeg, for a video) finds it.
    """
    p = Path(path)
    return p.with_name(f".{p.stem}.partial{p.suffix}")


def check_regular(path: str | Path) -> None:
    """Raise :class:`OutputError` if ``path`` exists and is not a regular file (``force`` does not matter)."""
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except OSError:
        return  # missing (or a dangling symlink): a new file is made
    if stat.S_ISDIR(mode):
        raise OutputError(f"{p}: is a folder, not a file")
    if not stat.S_ISREG(mode):
        kind = (
            "a FIFO" if stat.S_ISFIFO(mode)
            else "a device node" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file"
        )  # fmt: skip
        raise OutputError(
            f"{p}: is {kind}, not a regular file; an output never replaces it (not even with --force)"
        )


def check_outputs(
    outputs: Mapping[str, str | Path | None],
    force: bool = False,
    inputs: Mapping[str, str | Path | None] | None = None,
) -> None:
    """Check every output of one command before any work: each writable, no two the same file, none an input.

    Args:
        outputs: ``{"--log": path, "--video": path, ...}``; None values are skipped.
        force: Existing regular files may be replaced.
        inputs: Files the command reads (``{"--summary": ledger}``): no output may be one of them.

    Raises:
        OutputError: the first output at fault, naming it (two outputs that resolve to one file name both).
    """
    seen: dict[str, str] = {os.path.realpath(p): f"the input {f}" for f, p in (inputs or {}).items() if p}
    given = [(flag, path) for flag, path in outputs.items() if path is not None]
    for flag, path in given:  # first: one file named twice (with --force too)
        key = os.path.realpath(path)
        if key in seen:
            raise OutputError(
                f"{path}: {seen[key]} and {flag} are the same file; give each output its own name"
            )
        seen[key] = flag
    for _, path in given:
        check_writable(path, force=force)


def check_writable(path: str | Path, force: bool = False) -> Path:
    """Raise :class:`OutputError` unless ``path`` may be written now (before any work is done)."""
    p = Path(path)
    check_regular(p)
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
    check_regular(p)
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
