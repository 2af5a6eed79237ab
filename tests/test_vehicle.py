"""Tests of the MuJoCo vehicle model: compiling, names, read-back, validation, direction."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from twowheel_mj.physics.feedforward import ServoFeedforward
from twowheel_mj.physics.names import VehicleIndex
from twowheel_mj.physics.params import VehicleParams
from twowheel_mj.physics.spec import make_model, make_spec, scene_path
from twowheel_mj.physics.vehicle import Vehicle, read_geometry


def _warnings(data: mujoco.MjData) -> int:
    return sum(int(w.number) for w in data.warning)


def _drive(
    model: mujoco.MjModel, v_l: float, v_r: float, seconds: float
) -> tuple[mujoco.MjData, VehicleIndex]:
    """Drives both wheels at V / r (V in m/s) for ``seconds``, through the runner's servo model
    (the velocity servos plus the steady load torque as feedforward, `ServoFeedforward`)."""
    ix = VehicleIndex.from_model(model)
    geometry = read_geometry(model)
    r = geometry.wheel_radius
    servo = ServoFeedforward(Vehicle(model, ix, geometry, VehicleParams()))
    data = mujoco.MjData(model)
    data.ctrl[[ix.left_motor, ix.right_motor]] = servo(np.array([v_l / r, v_r / r]))
    mujoco.mj_step(model, data, nstep=round(seconds / model.opt.timestep))
    return data, ix


def _yaw(data: mujoco.MjData, ix: VehicleIndex) -> float:
    w, x, y, z = data.qpos[ix.root_qpos_adr + 3 : ix.root_qpos_adr + 7]
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return make_model()


def test_compiles_and_rests_without_warnings(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    ix = VehicleIndex.from_model(model)
    mujoco.mj_step(model, data, nstep=round(0.5 / model.opt.timestep))
    settled = data.site_xpos[ix.axle_site, :2].copy()
    mujoco.mj_step(model, data, nstep=round(1.5 / model.opt.timestep))
    assert _warnings(data) == 0
    # Settling moves P once: the contacts sink in and the chassis pitches about the wheels,
    # 15.4 um back (the caster's tapering impedance sinks it deeper than the wheels); 2e-5 m.
    np.testing.assert_allclose(settled, [0.0, 0.0], atol=2e-5)
    # Then it stays put: 1e-9 m in 1.5 s, against 1e-12 m measured.
    np.testing.assert_allclose(data.site_xpos[ix.axle_site, :2], settled, atol=1e-9)


def test_raw_scene_equals_paper_preset(model: mujoco.MjModel) -> None:
    # The numbers written in twowheel.xml are the paper preset's; only rounding in the XML
    # (6 significant digits) separates them.
    raw = mujoco.MjModel.from_xml_path(scene_path())
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos", "geom_size", "geom_pos"):
        np.testing.assert_allclose(getattr(raw, field), getattr(model, field), rtol=1e-5, atol=1e-9)
    for field in ("geom_friction", "geom_solref", "geom_solimp", "actuator_gainprm"):
        np.testing.assert_array_equal(getattr(raw, field), getattr(model, field))
    assert raw.opt.impratio == model.opt.impratio and raw.opt.cone == model.opt.cone


def test_index_resolves_every_name(model: mujoco.MjModel) -> None:
    ix = VehicleIndex.from_model(model)
    names = {
        "chassis_body": (mujoco.mjtObj.mjOBJ_BODY, "chassis"),
        "left_motor": (mujoco.mjtObj.mjOBJ_ACTUATOR, "left_wheel_motor"),
        "right_motor": (mujoco.mjtObj.mjOBJ_ACTUATOR, "right_wheel_motor"),
        "left_wheel_geom": (mujoco.mjtObj.mjOBJ_GEOM, "left_wheel_collision"),
        "right_wheel_geom": (mujoco.mjtObj.mjOBJ_GEOM, "right_wheel_collision"),
        "caster_geom": (mujoco.mjtObj.mjOBJ_GEOM, "caster"),
        "floor_geom": (mujoco.mjtObj.mjOBJ_GEOM, "floor"),
        "axle_site": (mujoco.mjtObj.mjOBJ_SITE, "axle_mid"),
    }
    for field, (obj, name) in names.items():
        assert getattr(ix, field) == mujoco.mj_name2id(model, obj, name) >= 0, field
    root = model.joint("root")
    assert model.jnt_type[root.id] == mujoco.mjtJoint.mjJNT_FREE
    assert (ix.root_qpos_adr, ix.root_qvel_adr) == (root.qposadr[0], root.dofadr[0])
    assert ix.left_wheel_qpos_adr == model.joint("left_wheel_joint").qposadr[0]
    assert ix.right_wheel_qvel_adr == model.joint("right_wheel_joint").dofadr[0]


def test_index_names_missing_element() -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_body(name="other")
    with pytest.raises(ValueError, match="model has no joint named 'root'; build it with"):
        VehicleIndex.from_model(spec.compile())


@pytest.mark.parametrize(
    "params", [VehicleParams.paper(), VehicleParams.indoor()], ids=["paper", "indoor"]
)
def test_read_geometry_matches_params(params: VehicleParams) -> None:
    g = read_geometry(make_model(params))
    # Read back from float64 model arrays that were written from these floats: exact up to
    # the arithmetic of (y_left - y_right) / 2.
    assert g.half_width == pytest.approx(params.half_width, rel=1e-12)
    assert g.wheel_radius == params.wheel_radius
    assert g.caster_offset == params.caster_offset
    assert g.total_mass == pytest.approx(params.total_mass, rel=1e-12)
    assert g.caster_share == pytest.approx(params.caster_weight_share, rel=1e-12)
    assert 0 < g.caster_share < 1


def test_paper_preset_is_default() -> None:
    assert VehicleParams.paper() == VehicleParams()
    assert VehicleParams.paper().half_width == 1.8


@pytest.mark.parametrize("params", [VehicleParams.paper(), VehicleParams.indoor()])
def test_presets_step_without_warnings(params: VehicleParams) -> None:
    data, _ = _drive(make_model(params), 0.0, 0.0, 1.0)
    assert _warnings(data) == 0


@pytest.mark.parametrize("wheel_geom", ["sphere", "ellipsoid", "cylinder"])
def test_wheel_geom_types_compile(wheel_geom: str) -> None:
    model = make_model(VehicleParams(wheel_geom=wheel_geom))
    ix = VehicleIndex.from_model(model)
    assert model.geom_type[ix.left_wheel_geom] == getattr(
        mujoco.mjtGeom, f"mjGEOM_{wheel_geom.upper()}"
    )


def test_spec_is_editable() -> None:
    params = VehicleParams(timestep=0.001, cone="pyramidal")
    spec = make_spec(params)
    assert spec.option.timestep == 0.001
    assert spec.option.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    act = spec.actuator("left_wheel_motor")
    # the derived gain scales with 1/timestep: twice the default vehicle's at half its step
    assert act.gainprm[0] == -act.biasprm[2] == params.servo_gain
    assert params.servo_gain == pytest.approx(2 * VehicleParams().servo_gain, rel=1e-12)


BAD = [
    ("half_width", -1.0, r"half_width must be a finite number > 0 m, got -1.0"),
    ("half_width", math.nan, "half_width must be a finite number"),
    ("half_width", True, "half_width must be a finite number"),
    ("wheel_radius", 0.0, "wheel_radius must be a finite number > 0 m"),
    ("wheel_width", 4.0, r"wheel_width must be < 2 \* half_width"),
    ("chassis_mass", -5.0, "chassis_mass must be a finite number > 0 kg"),
    ("wheel_mass", 0.0, "wheel_mass must be a finite number > 0 kg"),
    ("com_height", 0.0, "com_height must be a finite number > 0 m"),
    ("caster_offset", 0.0, "caster_offset must be a finite nonzero number"),
    ("caster_radius", 1.0, "caster_radius must be <= wheel_radius"),
    ("com_offset", 0.3, "com_offset must be strictly between the axle"),
    ("com_offset", -2.0, "com_offset must be strictly between the axle"),
    ("caster_kind", "swivel", "caster_kind must be one of 'ball'"),
    ("friction", -0.1, r"friction must be a finite number in \(0, 10\]"),
    ("cone", "round", "cone must be one of 'elliptic', 'pyramidal'"),
    ("impratio", 0.5, "impratio must be a finite number >= 1"),
    ("wheel_geom", "box", "wheel_geom must be one of 'sphere', 'ellipsoid', 'cylinder'"),
    ("actuator_kv", 0.0, "actuator_kv must be a finite number > 0 N m s/rad"),
    ("torque_limit", -1.0, "torque_limit must be a finite number > 0 N m"),
    ("max_wheel_speed", math.inf, "max_wheel_speed must be a finite number > 0 rad/s"),
    ("timestep", 0.1, r"timestep must be a finite number in \[1e-06, 0.01\] s"),
    ("integrator", "leapfrog", "integrator must be one of 'Euler'"),
    (
        "integrator",
        "Euler",
        "integrator must be 'discrete', 'implicitfast' or 'implicit' when actuator_kv",
    ),
    ("solref", (0.004,), r"solref must be a tuple \(timeconst s, dampratio\)"),
    ("solref", (0.001, 1.0), r"solref must be timeconst >= 2 \* timestep"),
    ("solimp", (0.99, 0.9, 0.001), r"solimp must be a tuple \(dmin, dmax, width m\)"),
    ("solimp", [0.9, 0.95, 0.001], r"solimp must be a tuple"),
    ("left_wheel_radius_scale", 0.0, r"left_wheel_radius_scale must be a finite number in"),
    ("right_wheel_radius_scale", math.nan, r"right_wheel_radius_scale must be a finite number"),
]


@pytest.mark.parametrize(("field", "value", "message"), BAD, ids=[f"{b[0]}={b[1]!r}" for b in BAD])
def test_validation_names_the_field(field: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(VehicleParams(), **{field: value})


def test_straight_run_moves_forward(model: mujoco.MjModel) -> None:
    data, ix = _drive(model, 1.0, 1.0, 2.0)
    x, y = data.site_xpos[ix.axle_site, :2]
    # 1 m/s for 2 s less the speed-loop/torque-limited start (< 0.1 s): between 1.8 and 2 m.
    assert 1.8 < x < 2.0
    # Symmetric wheels: lateral offset and heading stay at round-off level (1e-6 m, 1e-6 rad).
    assert abs(y) < 1e-6
    assert abs(_yaw(data, ix)) < 1e-6
    assert data.qvel[ix.left_wheel_qvel_adr] > 0 and data.qvel[ix.right_wheel_qvel_adr] > 0
    assert _warnings(data) == 0


def test_spin_turns_counterclockwise(model: mujoco.MjModel) -> None:
    # V_R = -V_L = 1 m/s: omega = +1 / 1.8 rad/s (eq 7), counterclockwise, P fixed.
    data, ix = _drive(model, -1.0, 1.0, 1.0)
    yaw_1 = _yaw(data, ix)
    p_1 = data.site_xpos[ix.axle_site, :2].copy()
    mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
    rate = _yaw(data, ix) - yaw_1  # over 1 s, after the ~0.1 s torque-limited spin-up
    assert yaw_1 > 0
    # Measured 2.6e-6 below 1 / 1.8 (the servo's creep); bound 3e-5 (12x). The project's spin
    # target is 1%; a half width 1 mm off in the model (5.6e-4 in omega) fails here.
    assert rate == pytest.approx(1.0 / 1.8, rel=3e-5)
    # P stays on the spot after the start: 1 mm/s (measured 0.0 cm per 11 s turn).
    assert np.linalg.norm(data.site_xpos[ix.axle_site, :2] - p_1) < 1e-3
    assert _warnings(data) == 0


def test_deterministic(model: mujoco.MjModel) -> None:
    a, _ = _drive(model, 2.0, 5.0, 0.5)
    b, _ = _drive(model, 2.0, 5.0, 0.5)
    np.testing.assert_array_equal(a.qpos, b.qpos)


def test_mis_built_wheels_keep_nominal_radius() -> None:
    # A mis-built vehicle: the geometry reports the built radii beside the nominal one (what the
    # controller uses), and the chassis stays level (both wheels touch the floor).
    params = VehicleParams(left_wheel_radius_scale=0.99, right_wheel_radius_scale=1.01)
    model = make_model(params)
    g = read_geometry(model)
    assert g.wheel_radius == 0.35
    assert g.left_wheel_radius == pytest.approx(0.3465, rel=1e-12)
    assert g.right_wheel_radius == pytest.approx(0.3535, rel=1e-12)
    data, ix = _drive(model, 0.0, 0.0, 1.0)
    w, x, y, z = data.qpos[ix.root_qpos_adr + 3 : ix.root_qpos_adr + 7]
    # Roll below 1e-5 rad: the wheel centres moved by r_i - r, not the chassis (a 3.5 mm radius
    # difference across 3.6 m would otherwise roll it by 1e-3 rad).
    assert abs(2 * (w * x + y * z)) < 1e-5
    assert _warnings(data) == 0


def test_default_wheel_scales_change_nothing() -> None:
    a = make_model(VehicleParams())
    b = make_model(VehicleParams(left_wheel_radius_scale=1.0, right_wheel_radius_scale=1.0))
    for field in ("body_pos", "body_inertia", "geom_size"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert read_geometry(a).left_wheel_radius == read_geometry(a).wheel_radius


def test_the_clis_preset_names_are_the_vehicles():
    """The CLI keeps its own copy (its start must not import mujoco): the two agree."""
    from twowheel_mj.commands import _common
    from twowheel_mj.physics import params

    assert _common.PRESETS == params.PRESETS
    for name in params.PRESETS:
        assert params.VehicleParams.resolve(name) == getattr(params.VehicleParams, name)()


def test_a_model_built_without_textures_steps_the_same_bit_for_bit():
    """`Vehicle.build(textures=False)` (a sweep's models) leaves out only the scene's 5 MB of
    texels: the same qpos after 300 steps of a turn (planted: the option also nudging the
    timestep by 1e-12 s, the states then differ)."""
    with_textures, without = Vehicle.build(), Vehicle.build(textures=False)
    assert with_textures.model.ntexdata > 1_000_000 and without.model.ntexdata == 0
    states = []
    for vehicle in (with_textures, without):
        model = vehicle.model
        data = mujoco.MjData(model)
        data.ctrl[[vehicle.index.left_motor, vehicle.index.right_motor]] = (5.0, 9.0)
        mujoco.mj_step(model, data, nstep=300)
        states.append(np.concatenate([data.qpos, data.qvel, data.sensordata]))
    assert np.array_equal(states[0], states[1])
