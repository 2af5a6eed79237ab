"""Output files: checked before any work, written whole or not at all, nothing left behind.

A command checks every output it will write before it computes anything (`check_output_file`,
`check_output_folder`), so that a bad last option cannot cost a finished first file. Each file is
then written under a temporary name in its target folder and renamed onto the target when
complete (`writing`, `atomic_write`): a reader never sees half a file, and a failure (a full disk,
an exception, Ctrl-C, SIGTERM) deletes the temporary. `created_folder` removes the folders it made
if the job fails before writing into them.

Temporary names are ``.NAME.RANDOM.part.SUFFIX`` beside ``NAME.SUFFIX`` (hidden, marked ``.part``,
the suffix kept so that ffmpeg picks the container from it).

SIGTERM is turned into `Terminated` (a `KeyboardInterrupt`) by `sigterm_raises`, which the
command line installs: the clean-up that runs on Ctrl-C runs on SIGTERM too.
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import tempfile
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path

from twowheel_mj.utils.inputs import file_kind

__all__ = [
    "TEMPORARY_MARK",
    "OutputError",
    "Terminated",
    "atomic_write",
    "check_output_file",
    "check_output_folder",
    "created_folder",
    "is_temporary",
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


def check_output_file(
    path: str | os.PathLike[str],
    *,
    what: str = "output file",
    suffixes: Sequence[str] | None = None,
) -> Path:
    """Refuse, before any work, an output file that cannot be written (the message names it).

    Accepted: a new name in an existing, writable folder, or an existing regular file (it is
    replaced when the new one is complete).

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
    target = _named(path, what)
    if suffixes is not None and target.suffix.lower() not in suffixes:
        raise ValueError(f"{what} {str(target)!r} must end in {' or '.join(suffixes)}")
    try:
        mode = os.stat(target).st_mode
    except OSError:  # a new name (or a dangling link, which the rename replaces), or no folder
        mode = None
    if mode is not None and stat.S_ISDIR(mode):
        raise ValueError(f"{what} {str(target)!r} is a folder; give a file name")
    if mode is not None and not stat.S_ISREG(mode):  # the rename would replace a FIFO, /dev/...
        raise ValueError(
            f"{what} {str(target)!r} is {file_kind(mode)}; give a regular file or a new name"
        )
    folder = target.parent
    if not folder.exists():
        raise ValueError(f"output folder {str(folder)!r} for {str(target)!r} does not exist")
    if not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r} for {str(target)!r} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"output folder {str(folder)!r} for {str(target)!r} is not writable")
    return target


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
    target = check_output_file(path, what=what)
    suffix = "".join(target.suffixes[-1:]).lower()
    try:
        handle, name = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=TEMPORARY_MARK + suffix, dir=target.parent
        )
    except OSError as error:
        raise OutputError(f"cannot write {str(target)!r}: {error.strerror}") from None
    temporary = Path(name)
    try:
        os.close(handle)
        yield temporary
        os.chmod(temporary, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual mode
        os.replace(temporary, target)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        raise OutputError(f"cannot write {str(target)!r}: {error.strerror or error}") from None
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


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """While the block runs, SIGTERM raises `Terminated` in the main thread (then restored).

    Python's default for SIGTERM is to die at once, skipping every ``finally``: temporaries and
    half-made folders would stay. A second SIGTERM during the clean-up is ignored. Outside the
    main thread (where signals cannot be handled) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raised = []

    def terminate(signum: int, frame: object) -> None:
        if not raised:
            raised.append(signum)
            raise Terminated

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
