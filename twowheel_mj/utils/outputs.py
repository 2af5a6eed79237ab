"""Output files: checked before any work, written whole or not at all, nothing left behind.

A command checks every output it will write before it computes anything (`check_output_file`,
`check_output_folder`), so that a bad last option cannot cost a finished first file. Each file is
then written under a temporary name in its target folder and renamed onto the target when
complete (`writing`, `atomic_write`): a reader never sees half a file, and a failure (a full disk,
an exception, Ctrl-C, SIGTERM) deletes the temporary. `created_folder` removes the folders it made
if the job fails before writing into them.

Temporary names are ``.NAME.RANDOM.part.SUFFIX`` beside ``NAME.SUFFIX`` (hidden, marked ``.part``,
the suffix kept so that ffmpeg picks the container from it).

An output is only ever renamed onto a regular file or a new name. A link is followed to the file
it names (the link stays); a link into ``/proc`` or ``/dev`` (``/dev/stdout``), a FIFO, a
device or a socket is refused, as is a name ending in ``/`` (a folder's). `check_distinct`
refuses an output that is one of a command's inputs or another of its outputs (same resolved
path, or same inode).

`locked` holds an advisory lock (``fcntl.flock`` on ``.NAME.lock`` beside the output) while a
file is being made: a second process writing the same output is refused with one line naming
the first, and the lock goes with the process on any exit (``kill -9`` included). `writing`
takes it for the write; a sweep holds it for its whole run.

SIGTERM is turned into `Terminated` (a `KeyboardInterrupt`) by `sigterm_raises`, which the
command line installs: the clean-up that runs on Ctrl-C runs on SIGTERM too.
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from twowheel_mj.utils.inputs import file_kind

__all__ = [
    "TEMPORARY_MARK",
    "OutputError",
    "Terminated",
    "atomic_write",
    "check_distinct",
    "check_output_file",
    "check_output_folder",
    "created_folder",
    "is_temporary",
    "locked",
    "resolve_output",
    "sigterm_raises",
    "writing",
]

TEMPORARY_MARK = ".part"
"""What every temporary output name carries (``.NAME.RANDOM.part.SUFFIX``)."""


class OutputError(ValueError):
    """An output that cannot be written (a full disk, a folder gone): one line naming the file.

    A ValueError so that the command line reports it as one line with exit status 2.
    """


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread by `sigterm_raises`: clean-up as for Ctrl-C."""


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once at import: os.umask can only be read by setting it, which would briefly change it
# for every thread of the process.
_UMASK = _read_umask()


def _named(path: str | os.PathLike[str], what: str) -> Path:
    if not isinstance(path, str | os.PathLike) or not str(os.fspath(path)).strip():
        raise ValueError(f"{what} must be a non-empty path, got {path!r}")
    return Path(path)


MAX_LINKS = 40
"""Most links followed from an output name to its file (Linux's own limit, ELOOP)."""

_STREAM_FOLDERS = ("/proc/", "/dev/")
"""Where a link makes an output a stream or a device (``/dev/stdout`` -> ``/proc/self/fd/1``):
the file found there is the terminal's or a pipe's, not one to replace."""


def resolve_output(path: str | os.PathLike[str], *, what: str = "output file") -> Path:
    """The file a write to ``path`` lands in: links followed (the links themselves stay).

    Raises:
      ValueError: a name ending in ``/``, a loop of links, or a link into ``/proc`` or ``/dev``
        (a stream or a device: renaming onto it would replace a system file).
    """
    target = _named(path, what)
    text = os.fspath(path)
    if text.endswith(("/", os.sep)) or target.name in ("", ".", ".."):
        raise ValueError(f"{what} {text!r} names a folder (it ends in '/'); give a file name")
    hops = 0
    while target.is_symlink():
        hops += 1
        if hops > MAX_LINKS:
            raise ValueError(f"{what} {text!r} is a loop of links")
        link = Path(os.readlink(target))
        target = link if link.is_absolute() else target.parent / link
        shown = os.path.abspath(target)
        if shown.startswith(_STREAM_FOLDERS) or shown in ("/proc", "/dev"):
            try:
                mode = os.stat(text).st_mode
            except OSError:
                mode = stat.S_IFREG
            kind = file_kind(mode) if not stat.S_ISREG(mode) else f"a link to {shown!r}, a stream"
            raise ValueError(f"{what} {text!r} is {kind}; give a regular file or a new name")
    return target


def check_output_file(
    path: str | os.PathLike[str],
    *,
    what: str = "output file",
    suffixes: Sequence[str] | None = None,
) -> Path:
    """Refuse, before any work, an output file that cannot be written (the message names it).

    Accepted: a new name in an existing, writable folder, or an existing regular file (it is
    replaced when the new one is complete), or a link to either (the file it names is written;
    the link stays). Refused besides: a name ending in ``/``, a link into ``/proc`` or ``/dev``
    (`resolve_output`).

    Args:
      path: the file.
      what: what it is, for the message (``"video file"``).
      suffixes: the endings allowed (``(".mp4", ".gif")``, any case); None allows any.

    Returns:
      ``path`` as a Path.

    Raises:
      ValueError: an empty name, a wrong suffix, a missing or unwritable folder, or a path that
        is a folder, a FIFO, a device or another special file.
    """
    shown = _named(path, what)
    if suffixes is not None and shown.suffix.lower() not in suffixes:
        raise ValueError(f"{what} {str(shown)!r} must end in {' or '.join(suffixes)}")
    target = resolve_output(path, what=what)  # the file a link names: the write goes there
    try:
        mode = os.lstat(target).st_mode
    except OSError:  # a new name (a dangling link's target is made), or no folder
        mode = None
    if mode is not None and stat.S_ISDIR(mode):
        raise ValueError(f"{what} {str(target)!r} is a folder; give a file name")
    if mode is not None and not stat.S_ISREG(mode):  # the rename would replace a FIFO, /dev/...
        raise ValueError(
            f"{what} {str(shown)!r} is {file_kind(mode)}; give a regular file or a new name"
        )
    folder = target.parent
    if not folder.exists():
        raise ValueError(f"output folder {str(folder)!r} for {str(target)!r} does not exist")
    if not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r} for {str(target)!r} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"output folder {str(folder)!r} for {str(target)!r} is not writable")
    return shown


def _identity(path: str | os.PathLike[str]) -> tuple[str, tuple[int, int] | None]:
    """A path's resolved name and, if it exists, its (device, inode)."""
    resolved = os.path.realpath(path)
    try:
        status = os.stat(resolved)
    except OSError:
        return resolved, None
    return resolved, (status.st_dev, status.st_ino)


def check_distinct(
    outputs: dict[str, str | os.PathLike[str] | None],
    inputs: dict[str, str | os.PathLike[str] | None] | None = None,
) -> None:
    """Refuse an output that is one of the inputs or another output (before any work).

    Args:
      outputs: option -> path (``{"--csv": "run.csv", "--video": "run.mp4"}``); None is absent.
      inputs: option -> path of the files the command reads (``{"program": "p.json"}``); names
        that are not files (a preset) never match.

    Raises:
      ValueError: one line naming both options and the file.
    """
    seen: list[tuple[str, str, str, tuple[str, tuple[int, int] | None]]] = []
    for kind, named in (("input", inputs or {}), ("output", outputs)):
        for option, path in named.items():
            if path is None or (kind == "input" and not os.path.exists(path)):
                continue
            identity = _identity(path)
            resolved, inode = identity
            for other_kind, other, other_path, (other_resolved, other_inode) in seen:
                if kind == "input":  # two inputs may well be one file
                    break
                if resolved == other_resolved or (inode is not None and inode == other_inode):
                    role = "the input" if other_kind == "input" else "the output"
                    raise ValueError(
                        f"{option} {os.fspath(path)!r} is the same file as {role} {other} "
                        f"{os.fspath(other_path)!r}; give it another name"
                    )
            seen.append((kind, option, os.fspath(path), identity))


_HELD: dict[str, list] = {}
"""Locks this process holds: resolved output -> [how many `locked` blocks hold it, the lock
file's descriptor (or None), the lock file]; the last block to let go releases it."""


def _lock_name(target: Path) -> Path:
    return target.with_name(f".{target.name}.lock")


def _holder(handle: int) -> str:
    with contextlib.suppress(OSError):
        text = os.pread(handle, 300, 0).decode("utf-8", "replace")
        return " ".join(text.split())
    return ""


@contextlib.contextmanager
def locked(path: str | os.PathLike[str], *, what: str = "output file") -> Iterator[Path]:
    """Hold the write lock of ``path`` for the block (re-entrant within this process).

    Yields:
      The file the write lands in (`resolve_output`).

    Raises:
      OutputError: another process holds the lock (the message names it: its process id,
        command and start time).
    """
    target = resolve_output(path, what=what)
    key = os.path.abspath(target)
    entry = _HELD.get(key)
    if entry is None:
        entry = _HELD[key] = [0, *_take_lock(target, path, what)]
    entry[0] += 1
    try:
        yield target
    finally:
        # Blocks may end in any order (a store closed after the one made before it): the
        # lock is released when the last of them ends, not when the first one made does.
        entry[0] -= 1
        if entry[0] == 0:
            del _HELD[key]
            handle, lock = entry[1], entry[2]
            if handle is not None:
                with contextlib.suppress(OSError):
                    os.unlink(lock)
                os.close(handle)


def _take_lock(target: Path, path, what: str) -> tuple[int | None, Path]:
    """The write lock of ``target``: (its lock file's descriptor, or None where no lock is
    possible, the lock file), or OutputError naming the process that holds it."""
    lock = _lock_name(target)
    handle = None
    for _ in range(10):  # the holder removes the file as it lets go: lock the one in place
        try:
            handle = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
        except OSError:
            break  # no lock possible here (a read-only folder fails the write anyway)
        try:
            import fcntl

            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(handle) or "another process"
            os.close(handle)
            raise OutputError(
                f"{what} {os.fspath(path)!r} is being written by another process ({holder}); "
                "wait for it to finish or write to another name"
            ) from None
        except (ImportError, OSError):  # no flock (Windows, some network file systems)
            os.close(handle)
            handle = None
            break
        try:
            same = os.fstat(handle).st_ino == os.stat(lock).st_ino
        except OSError:
            same = False
        if same:
            break
        os.close(handle)
        handle = None
    if handle is not None:
        command = " ".join(os.path.basename(a) if i == 0 else a for i, a in enumerate(sys.argv))
        stamp = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime())
        with contextlib.suppress(OSError):  # a full disk: the lock holds, unnamed
            os.ftruncate(handle, 0)
            os.pwrite(handle, f"pid {os.getpid()}, since {stamp}: {command[:160]}".encode(), 0)
    return handle, lock


def check_output_folder(path: str | os.PathLike[str], *, what: str = "output folder") -> Path:
    """Refuse, before any work, a folder that cannot be created or written (creates nothing).

    Raises:
      ValueError: an empty name, a path that exists and is not a folder, or one whose nearest
        existing parent is not a writable folder.
    """
    folder = _named(path, what)
    shown = f"{what} {str(folder)!r}"
    if folder.exists():
        if not folder.is_dir():
            raise ValueError(f"{shown} exists and is not a folder")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise ValueError(f"{shown} is not writable")
        return folder
    parent = folder.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"{shown} cannot be created: {str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{shown} cannot be created: {str(parent)!r} is not writable")
    return folder


@contextlib.contextmanager
def created_folder(path: str | os.PathLike[str], *, what: str = "output folder") -> Iterator[Path]:
    """Create ``path`` (and missing parents) for a job; on failure remove those left empty.

    Yields:
      The folder. If the block raises (Ctrl-C and SIGTERM included), every folder this call
      created and that is still empty is removed again; the files a job finished stay.

    Raises:
      ValueError: as `check_output_folder`, or the folder cannot be made.
    """
    folder = check_output_folder(path, what=what)
    made = [p for p in (folder, *folder.parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{what} {str(folder)!r} cannot be created: {error.strerror}") from None
    try:
        yield folder
    except BaseException:
        for created in made:  # deepest first
            with contextlib.suppress(OSError):  # not empty (whole files stay), or gone
                created.rmdir()
        raise


def is_temporary(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is named as `writing` names its temporaries."""
    name = Path(path).name
    return name.startswith(".") and TEMPORARY_MARK in name


@contextlib.contextmanager
def writing(path: str | os.PathLike[str], *, what: str = "output file") -> Iterator[Path]:
    """A temporary file beside ``path`` to write; renamed onto ``path`` when the block ends.

    The temporary exists (empty, created exclusively) when the block starts; the block writes
    it by name, possibly from another process (ffmpeg). If the block raises, Ctrl-C and SIGTERM
    included, the temporary is deleted and ``path`` is untouched.

    Yields:
      The temporary's path.

    Raises:
      ValueError: ``path`` fails `check_output_file`.
      OutputError: an OSError while writing or renaming (e.g. the disk is full), naming the file.
    """
    shown = check_output_file(path, what=what)
    with locked(path, what=what) as target:  # the file a link names; the link stays
        suffix = "".join(shown.suffixes[-1:]).lower()
        try:
            handle, name = tempfile.mkstemp(
                prefix=f".{target.name}.", suffix=TEMPORARY_MARK + suffix, dir=target.parent
            )
        except OSError as error:
            raise OutputError(f"cannot write {str(shown)!r}: {error.strerror}") from None
        temporary = Path(name)
        try:
            os.close(handle)
            yield temporary
            os.chmod(temporary, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual mode
            os.replace(temporary, target)
        except OSError as error:
            temporary.unlink(missing_ok=True)
            raise OutputError(f"cannot write {str(shown)!r}: {error.strerror or error}") from None
        except BaseException:
            temporary.unlink(missing_ok=True)
            raise


def atomic_write(path: str | os.PathLike[str], payload: bytes) -> None:
    """Write ``payload`` to ``path`` through `writing`: whole or not at all.

    Raises:
      ValueError: ``path`` fails `check_output_file`.
      OutputError: the write failed (e.g. the disk is full); no file is left.
    """
    with writing(path) as temporary, open(temporary, "wb") as stream:
        stream.write(payload)


_SIGNALS_SEEN: list[int] = []
"""The signals `sigterm_raises`'s block has turned into exceptions so far (SIGINT, SIGTERM)."""


def signals_seen() -> tuple[int, ...]:
    """The signals raised as exceptions inside the latest `sigterm_raises` block, in order.

    A C extension that calls back into Python may swallow the exception a signal's handler
    raised and raise its own: pybind11 reports a `KeyboardInterrupt` raised while it converts
    an argument as ``TypeError: incompatible function arguments``, ctypes as its
    ``ArgumentError``. The command line reads this record to exit with the signal's status
    all the same."""
    return tuple(_SIGNALS_SEEN)


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """While the block runs, SIGTERM raises `Terminated` in the main thread (then restored), and
    each signal raised as an exception (SIGTERM, and SIGINT under Python's own handler) is
    recorded for `signals_seen`.

    Python's default for SIGTERM is to die at once, skipping every ``finally``: temporaries and
    half-made folders would stay. A second SIGTERM during the clean-up is ignored. Outside the
    main thread (where signals cannot be handled) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _SIGNALS_SEEN.clear()
    raised = []

    def terminate(signum: int, frame: object) -> None:
        if not raised:
            raised.append(signum)
            _SIGNALS_SEEN.append(signum)
            raise Terminated

    def interrupt(signum: int, frame: object) -> None:
        _SIGNALS_SEEN.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, terminate)
    # Ctrl-C as Python's own handler raises it, recorded; a handler the caller set is kept.
    previous_int = signal.getsignal(signal.SIGINT)
    if previous_int is signal.default_int_handler:
        signal.signal(signal.SIGINT, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if previous_int is signal.default_int_handler:
            signal.signal(signal.SIGINT, previous_int)
