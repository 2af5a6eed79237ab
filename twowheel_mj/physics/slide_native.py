"""The Coulomb slide model's stepping loop in C: `slide_native.c`, compiled on first use.

A sliding wheel's Coulomb force must be set before every physics step (`SlideFriction`), which
in Python costs some 30 us a step on top of MuJoCo's own 20-30 us: on the slip map, half of the
runner's time. `slide_native.c` runs `SingleEngine.step`'s loop (forces, servo hold, ``mj_step``,
slide update) in C with the same operations in the same order, so the trajectories are those of
the Python loop bit for bit (``tests/test_slide_native.py`` runs both).

The C file ships in the package and is compiled once per MuJoCo version with the system's C
compiler (``cc``, or ``$CC``) against the headers and library in MuJoCo's wheel, into
``$XDG_CACHE_HOME/twowheel_mj`` (``~/.cache/twowheel_mj``). Where there is no compiler, the
build fails, or ``TWOWHEEL_MJ_NATIVE=0`` is set, `library` returns None and the engines keep
the Python loop (the same numbers, slower).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import mujoco
import numpy as np

__all__ = ["NativeBatch", "NativePeriod", "NativeSlide", "compiler", "library"]

_SOURCE = Path(__file__).with_name("slide_native.c")
_OUT = Path("SLIDE_NATIVE_OUT")  # the output path's place in `_command`'s command
_LOCK = threading.Lock()
_LOADED: list = []  # [library or None] once tried

ERROR_SIZE = 512
"""Bytes of a MuJoCo error message passed back from C."""


class _Slide(ctypes.Structure):
    _fields_ = [
        ("root_qpos", ctypes.c_int), ("root_qvel", ctypes.c_int),
        ("spin_qvel", ctypes.c_int * 2), ("contact", ctypes.c_int * 2),
        ("bodies", ctypes.c_int * 2), ("geoms", ctypes.c_int * 2),
        ("motors", ctypes.c_int * 2), ("grip_condim", ctypes.c_int * 2),
        ("offset", (ctypes.c_double * 3) * 2), ("axis", (ctypes.c_double * 3) * 2),
        ("floor_z", ctypes.c_double),
        ("slide_speed", ctypes.c_double), ("lone_slide_speed", ctypes.c_double),
        ("grip_speed", ctypes.c_double), ("cone_share", ctypes.c_double),
        ("grip_checks", ctypes.c_int),
    ]  # fmt: skip


class _Sim(ctypes.Structure):
    _fields_ = [
        ("sliding", ctypes.c_void_p), ("calm", ctypes.c_void_p),
        ("last_slip", ctypes.c_void_p),
        ("mu", ctypes.c_double), ("kv", ctypes.c_double * 2), ("torque", ctypes.c_double * 2),
        ("enabled", ctypes.c_int),
    ]  # fmt: skip


class _Period(ctypes.Structure):
    _fields_ = [
        ("c", ctypes.c_void_p), ("m", ctypes.c_void_p), ("d", ctypes.c_void_p),
        ("s", ctypes.c_void_p), ("nstep", ctypes.c_int), ("steps_run", ctypes.c_int64),
        ("row", ctypes.c_void_p), ("pick", ctypes.c_int * 18), ("quat_x", ctypes.c_int),
        ("quat_y", ctypes.c_int), ("lift", ctypes.c_int * 2), ("rest", ctypes.c_double * 2),
        ("max_lift", ctypes.c_double), ("min_upright", ctypes.c_double),
        ("two_pi", ctypes.c_double), ("heading", ctypes.c_double),
        ("command", ctypes.c_double * 2), ("ctrl", ctypes.c_double * 2),
        ("feedforward", ctypes.c_int), ("ff_r", ctypes.c_double),
        ("ff_length", ctypes.c_double), ("ff_md", ctypes.c_double),
        ("ff_gain", ctypes.c_double), ("state", ctypes.c_double * 16),
        ("events", ctypes.c_void_p), ("cap", ctypes.c_int), ("nevents", ctypes.c_int),
        ("fine", ctypes.c_int), ("error", ctypes.c_char * ERROR_SIZE),
    ]  # fmt: skip


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "twowheel_mj"


def compiler() -> list[str] | None:
    """The C compiler's command (``$CC``, split as a shell would, else ``cc`` or ``gcc`` on
    the PATH), or None."""
    try:
        given = shlex.split(os.environ.get("CC", ""))
    except ValueError:  # an unbalanced quote: no command to run
        _note("has no compiler to build it ($CC does not parse)")
        return None
    if given:
        return given
    found = shutil.which("cc") or shutil.which("gcc")
    return None if found is None else [found]


def _command(source: Path, out: Path) -> list[str] | None:
    """The compile command of ``source`` into ``out`` (None: no compiler or no MuJoCo library)."""
    cc = compiler()
    package = Path(mujoco.__file__).parent
    libraries = sorted(package.glob("libmujoco.so*")) + sorted(package.glob("libmujoco*.dylib"))
    if cc is not None and not libraries:
        _note(f"finds no MuJoCo library to link in {package}")
    if cc is None or not libraries:
        return None
    return [
        *cc, "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math",
        f"-I{package / 'include'}", str(source), "-o", str(out), str(libraries[0]),
        f"-Wl,-rpath,{package}", "-lm",
    ]  # fmt: skip


def _note(why: str) -> None:
    print(f"twowheel_mj: the C slide loop {why}; the Python loop runs", file=sys.stderr)


def _build(target: Path, command: list[str]) -> bool:
    """Compile `slide_native.c` into ``target`` by ``command`` (`_command`'s, its output path
    `_OUT`); False (and a note on stderr) if it fails."""
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as scratch:
        built = Path(scratch) / target.name
        command = [str(built) if part == str(_OUT) else part for part in command]
        try:
            result = subprocess.run(command, capture_output=True, text=True, check=False)
        except OSError as error:  # the compiler named cannot be run
            _note(f"did not build ({error})")
            return False
        if result.returncode != 0:
            _note(f"did not build ({(result.stderr.strip().splitlines() or ['no message'])[0]})")
            return False
        os.replace(built, target)  # whole or not at all, against another process building it
    return True


def library():
    """The compiled slide loop (a ``ctypes.CDLL``), or None where it cannot be had (a note on
    stderr says why, but for no compiler at all or ``TWOWHEEL_MJ_NATIVE=0``)."""
    with _LOCK:
        if _LOADED:
            return _LOADED[0]
        lib = None
        if os.environ.get("TWOWHEEL_MJ_NATIVE", "1") != "0":
            try:
                lib = _built_library()
            except (OSError, RuntimeError) as error:  # no source, no home, an unwritable cache
                _note(f"cannot be built ({error})")
        _LOADED.append(lib)
        return lib


def _built_library():
    # The build's every input in its name: the source, the command, MuJoCo's version and place.
    command = _command(_SOURCE, _OUT)
    if command is None:
        return None
    digest = hashlib.sha256(_SOURCE.read_bytes())
    digest.update(f"{command} {mujoco.__version__} {sys.platform}".encode())
    target = _cache_dir() / f"slide_native_{digest.hexdigest()[:16]}.so"
    if target.exists():
        try:
            return _load(target)
        except OSError:  # damaged, or built against another MuJoCo: build it again
            target.unlink(missing_ok=True)
    if not _build(target, command):
        return None
    try:
        return _load(target)
    except OSError as error:  # e.g. a MuJoCo without the symbols the loop needs
        _note(f"does not load ({error})")
        return None


def _load(path: Path):
    lib = ctypes.CDLL(str(path))
    p, i, i64 = ctypes.c_void_p, ctypes.c_int, ctypes.c_int64
    lib.tw_run.argtypes = [p, p, p, p, i, p, p, p, p, i64, i, p, i, p, p, i]
    lib.tw_run.restype = i
    lib.tw_period_run.argtypes = [p]
    lib.tw_period_run.restype = i
    lib.tw_chunk.argtypes = [
        p, p, p, p, i, p, p, p, i, p, p, i, p, p, p, i, p, i64, i, p, i, p, p, p, i,
    ]  # fmt: skip
    lib.tw_chunk.restype = i
    return lib


def _pointer(array: np.ndarray, row: int = 0) -> int:
    """Address of ``array[row]`` (C-contiguous)."""
    return array.ctypes.data + row * array.strides[0]


class NativeSlide:
    """`SlideFriction`'s stepping in C, on its arrays in place.

    Args:
      slide: the slide model (its ``sliding``, ``calm``, ``last_slip`` are read and written
        where they are; its models' wheel condim too).
      lib: `library()`.
    """

    def __init__(self, slide, lib):
        from twowheel_mj.physics import slide_friction as sf

        self.slide, self.lib = slide, lib
        consts = _Slide()
        consts.root_qpos, consts.root_qvel = int(slide.root_qpos), int(slide.root_qvel)
        for name in ("spin_qvel", "contact", "bodies", "geoms", "motors", "grip_condim"):
            getattr(consts, name)[:] = [int(x) for x in getattr(slide, name)]
        for k in (0, 1):
            consts.offset[k][:] = [float(x) for x in slide.offset[k]]
            consts.axis[k][:] = [float(x) for x in slide.axis[k]]
        consts.floor_z = slide.floor_z
        consts.slide_speed, consts.lone_slide_speed = sf.SLIDE_SPEED, sf.LONE_SLIDE_SPEED
        consts.grip_speed, consts.cone_share = sf.GRIP_SPEED, 1 - sf.ON_CONE
        consts.grip_checks = sf.GRIP_CHECKS
        self._consts = consts
        for name, dtype in (("sliding", np.bool_), ("calm", np.int64), ("last_slip", float)):
            array = getattr(slide, name)
            if array.dtype != dtype or not array.flags.c_contiguous:
                raise ValueError(f"SlideFriction.{name} must be C-contiguous {np.dtype(dtype)}")

    def _sim(self, sim: int) -> _Sim:
        slide, row = self.slide, _Sim()
        row.sliding = _pointer(slide.sliding, sim)
        row.calm = _pointer(slide.calm, sim)
        row.last_slip = _pointer(slide.last_slip, sim)
        row.mu = float(slide.mu[sim, 0])
        row.kv[:] = [float(x) for x in slide.kv[sim]]
        row.torque[:] = [float(x) for x in slide.torque[sim]]
        row.enabled = int(bool(slide.enabled[sim]))
        return row

    def step(self, model: mujoco.MjModel, data: mujoco.MjData, nstep: int, steps_run: int) -> None:
        """`SingleEngine.step` of simulation 0 on ``data``: ``nstep`` physics steps after
        ``steps_run``, one stretch (`run`) on the command in ``data.ctrl``; raises
        ``mujoco.FatalError`` with MuJoCo's message where ``mj_step`` raised."""
        command = np.ascontiguousarray(data.ctrl[self.slide.motors])[None]
        plan = (np.array([steps_run + nstep], dtype=np.int64), command,
                np.full(1, -1, dtype=np.int32), 0)  # fmt: skip
        _, status, message = self.run(model, data, plan, steps_run, stop_on_warning=False)
        if status:
            raise mujoco.FatalError(message)

    def run(
        self, model, data, plan, first: int, *, stop_on_warning: bool = True
    ) -> tuple[np.ndarray, int, str]:
        """Stretches of simulation 0 on ``data`` in C (`tw_run`), stopping at a MuJoCo
        warning (unless not ``stop_on_warning``): ``plan`` (stretch_end (J,), ctrl (J, 2),
        record_row (J,), nrecord). Returns (the recorded sensor rows (nrecord, nsensordata),
        status 0 ran / 1 warned / 2 raised, MuJoCo's message); where it stopped, ``data`` is
        the caller's to set back."""
        stretch_end, ctrl, record_row, nrecord = plan
        if not ctrl.flags.c_contiguous:
            raise ValueError("the C slide loop needs the stretches' commands C-contiguous")
        steps, nstretch = int(stretch_end[-1]) - first, len(stretch_end)
        cap = 2 * steps + 2 * nstretch + 4
        events = np.empty((cap, 4), dtype=np.int64)
        out = np.zeros((nrecord, data.sensordata.shape[0]))
        count, error = ctypes.c_int(0), ctypes.create_string_buffer(ERROR_SIZE)
        sim = self._sim(0)  # alive through the call
        status = self.lib.tw_run(
            ctypes.addressof(self._consts), model._address, data._address,
            ctypes.addressof(sim), nstretch, stretch_end.ctypes.data, ctrl.ctypes.data,
            record_row.ctypes.data, out.ctypes.data, first, int(stop_on_warning),
            events.ctypes.data, cap,
            ctypes.byref(count), error, ERROR_SIZE,
        )  # fmt: skip
        self._record(events, count.value)
        return out, status, error.value.decode(errors="replace")

    def chunk_batch(self, models, datas, sims, arrays, plan, first, stop_on_warning, pool):
        """Stretches of the simulations ``sims`` (int array) of a batch in C (`tw_chunk`), one
        thread per scratch MjData of ``datas`` (on ``pool``, a thread pool, when there are
        several), each taking the next simulation not taken: ``arrays`` the batch's (states,
        sensordata, warnings), ``plan`` (stretch_end (J,), stretch_ctrl (len(sims), J, 2),
        record_row (J,), nrecord). Returns (the recorded sensor rows (len(sims), nrecord,
        nsensordata), status (len(sims),) 0 ran / 1 warned / 2 raised, {simulation: message}
        of those that raised)."""
        states, sensordata, warnings = arrays
        stretch_end, stretch_ctrl, record_row, nrecord = plan
        for name, array in (("states", states), ("sensordata", sensordata),
                            ("warnings", warnings), ("stretch_ctrl", stretch_ctrl)):  # fmt: skip
            if not array.flags.c_contiguous:
                raise ValueError(f"the C slide loop needs {name} C-contiguous")
        count, nstretch = len(sims), len(stretch_end)
        steps = int(stretch_end[-1]) - first
        cap = count * (2 * steps + 2 * nstretch + 4)  # every switch of the call fits one buffer
        rows = (_Sim * count)(*[self._sim(int(s)) for s in sims])
        pointers = (ctypes.c_void_p * count)(*[models[int(s)]._address for s in sims])
        ids = np.ascontiguousarray(sims, dtype=np.int32)
        out = np.zeros((count, nrecord, sensordata.shape[1]))
        status = np.zeros(count, dtype=np.int32)
        errors = ctypes.create_string_buffer(count * ERROR_SIZE)
        taken = ctypes.c_int(0)
        threads = datas[: max(1, min(len(datas), count))]

        def run(data):
            events, nevents = np.empty((cap, 4), dtype=np.int64), ctypes.c_int(0)
            self.lib.tw_chunk(
                ctypes.addressof(self._consts), pointers, data._address, ctypes.byref(taken),
                count, ids.ctypes.data, rows, states.ctypes.data, states.shape[1],
                sensordata.ctypes.data, warnings.ctypes.data, nstretch, stretch_end.ctypes.data,
                stretch_ctrl.ctypes.data, record_row.ctypes.data, nrecord, out.ctypes.data, first,
                int(stop_on_warning), events.ctypes.data, cap, ctypes.byref(nevents),
                status.ctypes.data, errors, ERROR_SIZE,
            )  # fmt: skip
            return events, nevents.value

        if pool is None or len(threads) == 1:
            found = [run(data) for data in threads]
        else:
            futures = [pool.submit(run, data) for data in threads]
            try:
                found = [future.result() for future in futures]
            except BaseException:  # a Ctrl-C: no thread may go on writing the batch's rows
                for future in futures:
                    future.exception()  # waits
                raise
        before = len(self.slide.events)
        for events, nevents in found:
            self._record(events, nevents)
        # The threads' switches in one order, whichever thread ran which simulation.
        self.slide.events[before:] = sorted(self.slide.events[before:])
        return out, status, _messages(errors.raw, sims, status == 2)

    def _record(self, events: np.ndarray, count: int) -> None:
        if count > len(events):
            raise RuntimeError("the C slide loop recorded more switches than it had room for")
        slide = self.slide
        slide._fresh = None  # the state moved on in C
        slide.events.extend(
            (int(step), int(sim), int(wheel), bool(state))
            for step, sim, wheel, state in events[:count].tolist()
        )


def _messages(raw: bytes, sims: np.ndarray, raised: np.ndarray) -> dict[int, str]:
    """{simulation: MuJoCo's message} of the ``raised`` (mask) among ``sims``, from the C
    calls' message buffer ``raw`` (`ERROR_SIZE` bytes each)."""
    return {
        int(sims[i]): raw[i * ERROR_SIZE : (i + 1) * ERROR_SIZE]
        .split(b"\0", 1)[0]
        .decode(errors="replace")
        for i in np.flatnonzero(raised)
    }


class NativeBatch:
    """`BatchEngine.step` of a slide-model batch in C: its live simulations split among
    ``nthread`` Python threads (the C call releases the GIL), each stepping its share one
    simulation at a time on its own scratch ``MjData``, loaded from and written back to the
    batch's rows (its ``mjSTATE_INTEGRATION`` state, sensors and warning counters), as
    ``mujoco.batch`` itself steps a simulation of a batch that is not persistent.

    Args:
      slide: the batch's slide model (its models are the batch's, `Batch.set_models`).
      lib: `library()`.
      model: the batch's model (the scratch data's layout).
      nthread: threads (0: all CPUs).
    """

    def __init__(self, slide, lib, model: mujoco.MjModel, nthread: int):
        self.native = NativeSlide(slide, lib)
        self.nthread = nthread if nthread > 0 else (os.cpu_count() or 1)
        self._data = [mujoco.MjData(model) for _ in range(self.nthread)]
        self._pool = ThreadPoolExecutor(self.nthread) if self.nthread > 1 else None

    def step(self, sims: np.ndarray, batch, sensordata: np.ndarray, ctrl, nstep: int, first: int):
        """`BatchEngine.step` of the simulations ``sims``: ``nstep`` physics steps after
        ``first``, each sending its servo command ``ctrl`` (len(sims), 2) (rad/s); returns
        {simulation: MuJoCo's message} for those that raised (they keep their state)."""
        plan = (np.array([first + nstep], dtype=np.int64), np.ascontiguousarray(ctrl)[:, None],
                np.full(1, -1, dtype=np.int32), 0)  # fmt: skip
        return self.chunk(sims, batch, sensordata, plan, first, stop_on_warning=False)[2]

    def chunk(self, sims, batch, sensordata, plan, first: int, *, stop_on_warning: bool = True):
        """`NativeSlide.chunk_batch` of ``sims`` on the threads; the same returns."""
        if batch.persistent:
            raise ValueError("the C slide loop steps a batch that is not persistent")
        if not len(sims):
            return np.zeros((0, plan[3], sensordata.shape[1])), np.zeros(0, np.int32), {}
        arrays = (batch.state, sensordata, batch.warning)
        return self.native.chunk_batch(self.native.slide.models, self._data, sims, arrays,
                                       plan, first, stop_on_warning, self._pool)  # fmt: skip


class NativePeriod:
    """A stepper's control period in C (`tw_period_run`): `Loop.hold`'s fast path (the steps,
    the slide model's checks, the sample's row, `SingleEngine.fine`'s fault check) and the
    observation's 16 numbers of `twowheel_mj.control.stepper.Stepper._state`, bit for bit,
    in one call whose arguments wait in one block (a ctypes call's argument conversion costs
    what the Python it replaces does).

    Args:
      native: the engine's `NativeSlide`.
      engine: the settled `SingleEngine` (its model, data, fault check's rest heights).
      pick: the 18 sensordata indices `Stepper._state` reads, in its order.
      max_steps: the most physics steps of a period.
      two_pi: the stepper's 2 pi (the heading's branch step).
    """

    def __init__(self, native: NativeSlide, engine, pick, max_steps: int, two_pi: float):
        from twowheel_mj.physics.faults import MIN_UPRIGHT

        faults = engine._faults
        self.native = native
        self._sim = native._sim(0)  # after settling: its friction and servo read
        self._events = np.empty((2 * max_steps + 4, 4), dtype=np.int64)
        self.max_steps = max_steps
        block = _Period()
        block.c = ctypes.addressof(native._consts)
        block.m, block.d = engine.model._address, engine.data._address
        block.s = ctypes.addressof(self._sim)
        block.pick[:] = [int(k) for k in pick]
        quat_x, quat_y, left, right = faults._fine_values(list(range(engine.model.nsensordata)))
        block.quat_x, block.quat_y, block.lift[:] = quat_x, quat_y, (left, right)
        rest = faults.rest_floats
        block.rest[:] = rest if rest is not None else (0.0, 0.0)
        block.max_lift = -1.0 if faults.max_wheel_lift is None else faults.max_wheel_lift
        block.min_upright, block.two_pi = MIN_UPRIGHT, two_pi
        block.events, block.cap = self._events.ctypes.data, len(self._events)
        servo = engine._servo  # the servo command as `SingleEngine.set_ctrl` makes it
        block.feedforward = int(servo.enabled)
        block.ff_r, block.ff_length = servo._r, servo._length
        block.ff_md, block.ff_gain = servo._md, servo._gain
        self.block = block
        self.state = np.frombuffer(block.state)  # a view of the numbers `run` writes
        self._address = ctypes.addressof(block)
        self._run = native.lib.tw_period_run
        self._rows = None  # (the recording's array, its address) last written into

    def run(self, nstep: int, steps_run: int, rows) -> bool:
        """One period of ``nstep`` steps after ``steps_run``: the servo command of the wheel
        speeds the caller put in ``block.ctrl`` (rad/s) sent as `SingleEngine.set_ctrl` sends
        it, its sample into row ``rows.n`` of the recording's rows (room made by the caller),
        the observation from the last heading and the command (m/s) in ``block.heading`` and
        ``block.command``; True when fine (its numbers in `state`, the new heading in
        ``block.heading``)."""
        block, data = self.block, rows.data
        if self._rows is None or self._rows[0] is not data:
            self._rows = (data, data.ctypes.data, data.strides[0])
        _, base, stride = self._rows
        block.nstep, block.steps_run = nstep, steps_run
        block.row = base + rows.n * stride
        status = self._run(self._address)
        if block.nevents:
            self.native._record(self._events, block.nevents)
        if status:
            raise mujoco.FatalError(block.error.decode(errors="replace"))
        return bool(block.fine)
