"""Files of the reproduction: atomic, deterministic, resumable.

Every file is written to a temporary name in its own folder first and renamed
over the target with :func:`os.replace` only once complete.  The rename is
atomic on POSIX and Windows, so a crash or Ctrl-C leaves either the old file,
the new one, or none, never half of one.  Every temporary, file or folder,
is named by one pattern, ``.<name>.<random>.part``; one left behind by a
killed process (``kill -9`` gives no chance to clean up) is removed by
:func:`remove_stale_parts` at the next start, and only by a run that holds
the folder's lock (:func:`folder_lock`), so that it never deletes the
temporaries of a run still writing.

The same inputs give byte-identical files: ``.npz`` archives carry a fixed
timestamp (numpy's own writer stamps each member with the current time);
figures are saved the same way by :func:`rlviz.reproduction.outputs.save_figure`.

A finished *piece* of work (one learner's runs under one setting) is one
``.npz`` file holding its arrays and, as a JSON string, the settings that
produced it; :func:`load_piece` returns it only if those settings match, so a
rerun resumes from what an interrupted run finished and recomputes anything
whose settings changed.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import json
import os
import shutil
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Iterator, Mapping

import numpy as np

__all__ = [
    "FolderLocked",
    "atomic_folder",
    "atomic_path",
    "folder_lock",
    "load_piece",
    "prepare_folder",
    "remove_stale_parts",
    "save_arrays",
    "save_piece",
    "write_bytes",
    "write_csv",
    "write_text",
]

_PART = ".part"
#: The lock file :func:`folder_lock` holds in the output folder.
LOCK_NAME = ".rlviz.lock"
#: The timestamp written into every ``.npz`` member (the earliest a zip file can hold).
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)
#: The settings are stored under this name inside a piece's ``.npz``.
_SETTINGS_KEY = "settings_json"


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    On any exception (``KeyboardInterrupt`` included) the temporary file is
    removed and ``path`` is left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(folder / "a.txt") as tmp:
    ...     _ = tmp.write_text("done")
    >>> (folder / "a.txt").read_text()
    'done'
    >>> try:
    ...     with atomic_path(folder / "b.txt") as tmp:
    ...         _ = tmp.write_text("half")
    ...         raise KeyboardInterrupt
    ... except KeyboardInterrupt:
    ...     pass
    >>> sorted(p.name for p in folder.iterdir())
    ['a.txt']
    """
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=_PART, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; results are for sharing
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_folder(path) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``, named as every temporary is; remove it afterwards.

    For writers that make their own files (Rerun's ``save``): they write into
    the folder, the caller moves the finished file over ``path`` with
    :func:`os.replace` before the block ends.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "r.rrd"
    >>> with atomic_folder(target) as folder:
    ...     _ = (folder / "r.rrd").write_text("data")
    ...     os.replace(folder / "r.rrd", target)
    >>> sorted(p.name for p in target.parent.iterdir())
    ['r.rrd']
    """
    path = Path(path)
    folder = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=_PART, dir=path.parent))
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def remove_stale_parts(folder) -> list[Path]:
    """Delete the temporaries a killed run left in ``folder`` (recursively).

    Only files and folders named like :func:`atomic_path`'s and
    :func:`atomic_folder`'s temporaries (``.<name>.<random>.part``) are touched.
    Call it only while holding :func:`folder_lock`.  Returns the paths removed.
    """
    removed = []
    for part in sorted(Path(folder).rglob(f".*{_PART}")):
        if part.is_dir() and not part.is_symlink():
            shutil.rmtree(part, ignore_errors=True)
        elif part.exists() or part.is_symlink():
            part.unlink(missing_ok=True)
        else:
            continue  # inside a folder removed just before
        removed.append(part)
    return removed


def prepare_folder(folder) -> Path:
    """Check that ``folder`` can hold the output, create it if missing, and return it.

    Checked before any work, so that a bad folder costs nothing: not empty,
    encodable as UTF-8 (Rerun writes only such paths), not a file, and
    creatable and writable (``/proc``, ``/sys`` and read-only folders are not).

    Raises
    ------
    ValueError
        With one line saying what is wrong with ``folder``.
    NotADirectoryError
        If ``folder`` is a file.

    Examples
    --------
    >>> prepare_folder("")
    Traceback (most recent call last):
        ...
    ValueError: the output folder must be named (got an empty name)
    """
    text = os.fspath(folder)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if not text:
        raise ValueError("the output folder must be named (got an empty name)")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"the output folder's name {text!r} is not valid UTF-8; choose another name") from None
    path = Path(text)
    try:
        if path.exists() and not path.is_dir():
            raise NotADirectoryError(f"{text!r} is a file, not a folder")
        path.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(prefix=".write-probe.", suffix=_PART, dir=path)
        probe.close()
    except NotADirectoryError as exc:
        if exc.strerror is None:  # ours, above
            raise
        raise ValueError(f"cannot write into {text[:80]!r}{'...' if len(text) > 80 else ''}: "
                         f"{exc.strerror}") from None
    except OSError as exc:
        raise ValueError(f"cannot write into {text[:80]!r}{'...' if len(text) > 80 else ''}: "
                         f"{exc.strerror or exc}") from None
    return path


class FolderLocked(RuntimeError):
    """Another live process holds the folder's lock.

    Attributes
    ----------
    pid : int or None
        The holder's process id, as it wrote it in the lock file (None if unreadable).
    """

    def __init__(self, folder, pid):
        self.folder, self.pid = Path(folder), pid
        holder = f"process {pid}" if pid is not None else "another process"
        super().__init__(f"{str(self.folder)!r} is in use by {holder} (a reproduction still running); "
                         "wait for it to finish, or choose another --out")


@contextlib.contextmanager
def folder_lock(folder) -> Iterator[Path]:
    """Hold an advisory, exclusive lock on ``folder`` for the duration of the block.

    The lock is :func:`fcntl.flock` on ``folder/.rlviz.lock``, which holds the
    holder's pid and is removed on release.  The operating system releases the
    lock when the holder exits, killed or not, so a lock file left by a killed
    run never blocks a later one.

    Raises
    ------
    FolderLocked
        At once (no waiting) when another live process holds the lock.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with folder_lock(folder):
    ...     pass
    """
    path = Path(folder) / LOCK_NAME
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            pid = _read_pid(fd)
            os.close(fd)
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            raise FolderLocked(folder, pid) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        # The holder removed the file between our open and our lock: lock the new one.
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield path
    finally:
        # Removed while still held (a run that opens it meanwhile sees another inode and
        # retries), so that a finished folder holds only results.
        path.unlink(missing_ok=True)
        os.close(fd)


def _read_pid(fd: int) -> int | None:
    try:
        return int(os.pread(fd, 32, 0).decode().strip())
    except (OSError, ValueError, UnicodeDecodeError):
        return None


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically; return the path."""
    return write_bytes(path, text.encode("utf-8"))


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    # numpy's savez stamps each member with the current time; a fixed stamp makes
    # the same arrays give the same bytes.
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue())
    return buffer.getvalue()


def save_arrays(path, arrays: Mapping[str, np.ndarray]) -> Path:
    """Save arrays as an ``.npz`` archive, atomically and byte-identical for equal arrays.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "a.npz"
    >>> _ = save_arrays(path, {"x": np.arange(3)})
    >>> np.load(path)["x"]
    array([0, 1, 2])
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"path must end in .npz; got {str(path)!r}")
    return write_bytes(path, _npz_bytes(arrays))


def save_piece(path, arrays: Mapping[str, np.ndarray], settings: Mapping) -> Path:
    """Save one finished piece of work: its arrays and the settings that produced them.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file to write (atomically, byte-identical for equal inputs).
    arrays : mapping of str to array_like
        The results; names must be valid identifiers and not ``settings_json``.
    settings : mapping
        JSON-serialisable settings (learner, gamma, seed, runs, epochs, ...).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "pgpe.npz"
    >>> _ = save_piece(path, {"returns": np.zeros((3, 2))}, {"learner": "pgpe", "seed": 0})
    >>> load_piece(path, {"learner": "pgpe", "seed": 0})["returns"].shape
    (3, 2)
    >>> load_piece(path, {"learner": "pgpe", "seed": 1}) is None
    True
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"path must end in .npz; got {str(path)!r}")
    if _SETTINGS_KEY in arrays:
        raise ValueError(f"arrays must not contain the reserved name {_SETTINGS_KEY!r}")
    payload = {name: np.asarray(value) for name, value in arrays.items()}
    payload[_SETTINGS_KEY] = np.asarray(_settings_json(settings))
    return write_bytes(path, _npz_bytes(payload))


def _settings_json(settings: Mapping) -> str:
    return json.dumps(dict(settings), sort_keys=True, separators=(",", ":"))


def load_piece(path, settings: Mapping) -> dict[str, np.ndarray] | None:
    """Load a piece saved by :func:`save_piece` if it exists and was made with ``settings``.

    Returns None when the file is missing, unreadable (a file from an older
    version, a truncated or bit-flipped copy) or was produced by other settings,
    meaning: compute it again.  Whether the arrays make sense (shapes, NaN) is
    for the caller, who knows what they should be.
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as archive:
            if _SETTINGS_KEY not in archive.files:
                return None
            if str(archive[_SETTINGS_KEY]) != _settings_json(settings):
                return None
            return {name: archive[name] for name in archive.files if name != _SETTINGS_KEY}
    except (OSError, ValueError, EOFError, KeyError, UnicodeDecodeError, zipfile.BadZipFile, zlib.error):
        # A damaged member raises zlib.error or BadZipFile (CRC); a damaged header ValueError.
        return None


def write_csv(path, columns: Mapping[str, np.ndarray], *, formats: Mapping[str, str] | None = None) -> Path:
    """Write equal-length 1-D columns as a CSV file with a header row, atomically.

    Parameters
    ----------
    path : str or Path
        The file to write.
    columns : mapping of str to (n,) array_like
        Column name to values, in order.
    formats : mapping of str to str, optional
        printf-style format per column (``"%d"``, ``"%.6g"``); default ``"%.9g"``,
        enough digits to read a float64 return back to within 1e-9.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
    >>> _ = write_csv(path, {"epoch": np.arange(2), "return": [0.25, np.inf]}, formats={"epoch": "%d"})
    >>> print(path.read_text(), end="")
    epoch,return
    0,0.25
    1,inf
    """
    names = list(columns)
    if not names:
        raise ValueError("columns must name at least one column")
    values = [np.asarray(columns[name]) for name in names]
    lengths = {v.shape for v in values}
    if len(lengths) != 1 or values[0].ndim != 1:
        raise ValueError(f"columns must be 1-D and of equal length; got shapes {[v.shape for v in values]}")
    formats = dict(formats or {})
    fmt = ",".join(formats.get(name, "%.9g") for name in names)
    buffer = io.StringIO()
    buffer.write(",".join(names) + "\n")
    if len(values[0]):
        np.savetxt(buffer, np.column_stack([v.astype(float) for v in values]), fmt=fmt, delimiter=",")
    return write_text(path, buffer.getvalue())

