"""Writing output files atomically: a reader sees the old file or the new one, never half of one.

Every output armbox writes (tables, reports, scene files, pictures) goes through
:func:`atomic_path`: the content is written to a temporary file in the destination's own folder
and then renamed over the destination (``os.replace``, atomic on POSIX and Windows within one
file system). A full disk, a killed process or an exception while writing leaves the previous
file untouched and no temporary file behind.

>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(folder / "a.txt", "new").read_text()
'new'
>>> sorted(p.name for p in folder.iterdir())
['a.txt']
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_text"]


def _new_file_mode(path: Path) -> int:
    """The permissions the written file gets: the replaced file's, else 0o666 less the umask."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write; renamed to ``path`` when the block ends without an exception.

    The temporary file lies in ``path``'s folder (so the rename stays on one file system) and
    is removed if the block raises (a full disk, Ctrl-C). The folder must exist.

    Args:
        path: the file to (re)place.

    Yields:
        The temporary file's path (the file exists, empty; write it by name).

    Raises:
        OSError: if the folder is missing or not writable, or the rename fails.
    """
    target = Path(path)
    fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _new_file_mode(target))
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, synced to disk; return the path."""
    with atomic_path(path) as tmp, tmp.open("w", encoding="utf-8", newline="") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    return Path(path)
