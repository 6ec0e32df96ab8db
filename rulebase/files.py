"""Files written whole or not at all.

Every writer of the project goes through :func:`atomic_path` (or :func:`atomic_write` and
:func:`write_text`): the content goes to a temporary name in the destination's folder and
is renamed into place (``os.replace``, atomic on POSIX within one file system) only when
it is complete, so an existing file is replaced by a complete one or not at all, and a
failure removes what it created.  :func:`check_output` checks a destination before any
work is done: its folder exists and is writable, it is not a folder, its suffix is known.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> _ = write_text(folder / "a.txt", "hello\\n")
>>> (folder / "a.txt").read_text()
'hello\\n'
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_path", "atomic_write", "check_output", "check_parent", "write_text"]


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def check_output(
    path: str | os.PathLike[str],
    suffixes: Iterable[str] | None = None,
    what: str = "output",
) -> Path:
    """Check that ``path`` can be written, before any work is done; return it as a Path.

    Parameters
    ----------
    path : str or path-like
        The destination file.
    suffixes : iterable of str, optional
        The accepted suffixes (``".csv"``), compared case-insensitively.
    what : str
        How the message names the destination (an option such as ``"--mcap"``).

    Raises
    ------
    ValueError
        An unknown suffix, or a destination that is a folder.
    FileNotFoundError
        The destination's folder does not exist.
    PermissionError
        The destination's folder (or an existing file) is not writable.
    """
    p = Path(os.fspath(path))
    if suffixes is not None:
        known = tuple(s.lower() for s in suffixes)
        if p.suffix.lower() not in known:
            raise ValueError(
                f"{what}: expected a file name ending in {' or '.join(known)}, but got {str(p)!r}"
            )
    if p.is_dir():
        raise ValueError(f"{what}: expected a file name, but {str(p)!r} is a folder")
    check_parent(p, what)
    if p.exists() and not os.access(p, os.W_OK):
        raise PermissionError(f"{what}: expected a writable file, but {str(p)!r} is read-only")
    return p


def check_parent(path: str | os.PathLike[str], what: str = "output") -> Path:
    """Check that the folder ``path`` would be created in exists and is writable; return it.

    Raises
    ------
    FileNotFoundError
        The folder does not exist.
    PermissionError
        The folder is not writable.
    """
    p = Path(os.fspath(path))
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(
            f"{what}: expected an existing folder for {str(p)!r}, but {str(folder)!r} "
            "does not exist"
        )
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(f"{what}: expected a writable folder, but {str(folder)!r} is not")
    return folder


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, keep_on_error: bool = False) -> Iterator[Path]:
    """A temporary path in ``path``'s folder, renamed to ``path`` when the block succeeds.

    For writers that take a file name (``savefig``, ``np.savez``, GraphML).  If the block
    raises, the temporary file is removed (or, with ``keep_on_error``, left for recovery)
    and ``path`` is untouched.  The temporary name keeps ``path``'s suffix, so writers that
    choose a format by suffix choose the same one.
    """
    target = Path(os.fspath(path))
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=folder
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, target)
    except BaseException:
        if not keep_on_error:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike[str],
    mode: str = "w",
    *,
    encoding: str | None = "utf-8",
    newline: str | None = None,
) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` and rename it to ``path`` when the block ends.

    ``mode`` is ``"w"`` (text) or ``"wb"``.  If the block raises, ``path`` is untouched
    and the temporary file is removed.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: expected mode 'w' or 'wb', but got {mode!r}")
    with atomic_path(path) as tmp:
        if mode == "wb":
            with open(tmp, "wb") as f:
                yield f
                f.flush()
                os.fsync(f.fileno())
        else:
            with open(tmp, "w", encoding=encoding, newline=newline) as f:
                yield f
                f.flush()
                os.fsync(f.fileno())


def write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` whole or not at all; return the path."""
    with atomic_write(path, "w", encoding=encoding) as f:
        f.write(text)
    return Path(os.fspath(path))
