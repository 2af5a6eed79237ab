"""The ``twowheel-mj`` command line: one subcommand per module in `twowheel_mj.commands`.

Every failure the user can cause (bad numbers, missing files, malformed programs) ends with one
line on stderr and exit status 2; nothing is written. Heavy imports (mujoco, matplotlib) happen
inside the subcommands, so ``twowheel-mj classify`` stays instant.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Sequence

PROG = "twowheel-mj"

# Subcommand modules, in the order --help lists them. Each has register(subparsers), which adds
# its parser and sets ``handler`` (args -> exit status) as a default.
COMMAND_MODULES = (
    "classify",
    "program",
    "drive",
    "path",
    "paper",
    "sweep",
    "calibrate",
    "view",
)


_NO_MUJOCO = ("classify", "program")
"""Subcommands that never import mujoco (the kinematics only)."""


class UsageError(Exception):
    """A command-line usage error (argparse's), reported as one line with exit status 2."""


# argparse's own pattern (-1, -.5) misses the exponent form: "-1e-3" was taken for an option, and
# "classify 1 -1e-3" refused as a missing argument. -inf and -nan parse too (and are refused by
# the value checks, naming the input).
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)


def _plain(text: str) -> str:
    """``text`` unless it holds ``_``: Python's float() and int() read "0_3" as 3 (digit
    grouping in source code), which on a command line is a typo, not three."""
    if "_" in text:
        raise ValueError(text)
    return text


def _float(text: str) -> float:
    return float(_plain(text))


def _int(text: str) -> int:
    return int(_plain(text))


_float.__name__, _int.__name__ = "float", "int"  # argparse names the type in its message


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER
        # every option of type=float or int, in every subcommand, parses as _float / _int
        self.register("type", float, _float)
        self.register("type", int, _int)

    def error(self, message: str) -> None:  # one line, no usage block
        raise UsageError(f"{self.prog}: error: {message} (see --help)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Liaw et al.'s two-wheel vehicle at constant speed: kinematics and physics.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(f"twowheel_mj.commands.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 2 bad input, 1 a run that failed otherwise:
    a sweep's lost cluster or failed chunks; 130 Ctrl-C, 143 SIGTERM, also when a command turns
    the signal into its own interrupt).

    Whatever fails ends in exactly one line on stderr: notes the command made are printed after
    it succeeds, or folded into that line.
    """
    from twowheel_mj.commands._common import take_notes
    from twowheel_mj.utils.outputs import sigterm_raises

    take_notes()  # none left from an earlier call in this process
    command = PROG
    try:
        with sigterm_raises():
            args = build_parser().parse_args(argv)
            command = f"{PROG} {args.command}"
            if args.command not in _NO_MUJOCO:  # MUJOCO_GL=bogus fails mujoco's own import
                from twowheel_mj.render.gl import check_gl_backend

                check_gl_backend(rendering=False)
            status = int(args.handler(args) or 0)
    except UsageError as error:
        return _fail(str(error), 2)
    except (ValueError, OSError) as error:
        return _fail(f"{command}: error: {error}", 2)
    except KeyboardInterrupt as interrupt:
        # a command may say what it kept (e.g. the finished rows of a sweep) in ``note``
        kept = getattr(interrupt, "note", "")
        terminated = _terminated(interrupt)
        what = "terminated" if terminated else "interrupted"
        message = f"{PROG}: {what}" + (f"; {kept}" if kept else "")
        return _fail(message, 143 if terminated else 130)
    except Exception as error:
        signalled = _swallowed_signal(error)
        if signalled is None:
            raise
        return _fail(f"{PROG}: {signalled}", 143 if signalled == "terminated" else 130)
    for line in take_notes():
        print(f"note: {line}", file=sys.stderr)
    return status


def _terminated(interrupt: BaseException) -> bool:
    """Whether ``interrupt`` is SIGTERM's, or was raised while handling it (a sweep turns the
    interrupt into its own, which keeps the finished rows: 143, not 130)."""
    from twowheel_mj.utils.outputs import Terminated

    seen: BaseException | None = interrupt
    for _ in range(100):  # a chain of contexts is short; a cycle must not hang
        if seen is None:
            return False
        if isinstance(seen, Terminated):
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def _swallowed_signal(error: BaseException) -> str | None:
    """'terminated' or 'interrupted' when ``error`` came after a signal's handler raised in this
    call (`signals_seen`), else None: a C call that converts its arguments in Python may swallow
    that exception and raise its own, as ctypes does (``ArgumentError("argument 2: Terminated:
    ")`` from the EGL renderer's ``eglMakeCurrent``) and pybind11 does (``TypeError:
    incompatible function arguments`` from MuJoCo's model editor, compiling a sweep's
    vehicle)."""
    import signal

    from twowheel_mj.utils.outputs import signals_seen

    seen = signals_seen()
    if not seen:
        return None
    return "terminated" if signal.SIGTERM in seen else "interrupted"


def _fail(message: str, status: int) -> int:
    """Print ``message`` and the notes as one stderr line; return ``status``."""
    from twowheel_mj.commands._common import take_notes

    text = " ".join([message, *(f"(note: {line})" for line in take_notes())])
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    print("; ".join(lines), file=sys.stderr)  # a message with lines of its own stays one line
    return status


if __name__ == "__main__":
    sys.exit(main())
