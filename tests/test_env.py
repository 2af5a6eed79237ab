"""The Gymnasium environment ``twowheel_mj/Track-v0`` (`twowheel_mj.control.env`)."""

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from twowheel_mj.control import env as track  # noqa: E402  (registers the id)

# check_env recommends actions normalised to [-1, 1]; ours are SI units on purpose (the issue's
# and ROS's convention; gymnasium.wrappers.RescaleAction normalises them). Every other warning
# is an error.
NORMALISE_ADVICE = ".*symmetric and normalized space"


@pytest.fixture(scope="module")
def env():
    environment = gym.make(track.ENV_ID)
    yield environment
    environment.close()


def test_make_after_import_twowheel_mj():
    """The README's way, in a fresh interpreter: import gymnasium, then twowheel_mj, then make;
    and the module:id form that needs no import."""
    code = (
        "import gymnasium as gym, twowheel_mj\n"
        "gym.make('twowheel_mj/Track-v0')\n"
        "gym.make('twowheel_mj.control.env:twowheel_mj/Track-v0', action='twist')\n"
        "print('ok')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"


@pytest.mark.parametrize(
    "action, normalize", [("wheels", False), ("twist", False), ("twist", True), ("residual", False)]
)
def test_check_env_passes(action, normalize):
    environment = track.TrackEnv(action=action, normalize=normalize)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=NORMALISE_ADVICE)
        check_env(environment, skip_render_check=True)


def test_a_thousand_random_steps_without_a_warning(env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.action_space.seed(3)
        observation, _ = env.reset(seed=3)
        ends = 0
        for _ in range(1000):
            observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert env.observation_space.contains(observation)
            # the tracking term exp(...) lies in (0, 1]; the effort (at most 1, weighted) and the
            # terminal penalty subtract: the reward lies in [-(penalty + effort weight), 1]
            low = -(env.unwrapped.terminal_penalty + env.unwrapped.effort_weight)
            assert np.isfinite(reward) and low <= reward <= 1
            if terminated or truncated:
                ends += 1
                observation, _ = env.reset()
    # Random wheel speeds wander off the stadium: episodes end on max_error (1 m) and restart.
    assert ends >= 1


def test_feedforward_follows_the_reference():
    """Sending the reference's own twist (observation entries 5 and 6), the vehicle follows the
    program within centimetres: the reference is the ramped profile's no-slip kinematics, so
    what is left is holding a ramping command for a period and the servo's lag (measured 7.2 mm
    at worst over the first 20 s of the stadium and over all of it; 2.6 cm when the feed-forward
    was the reference's value at the period's start instead of its middle; bound 1.5 cm)."""
    environment = track.TrackEnv(action="twist", random_start=False, start_noise=(0.0, 0.0))
    observation, _ = environment.reset()
    worst = 0.0
    for _ in range(1000):  # 20 s: the first straight and half of the first arc
        observation, _, terminated, truncated, info = environment.step(observation[5:7].copy())
        worst = max(worst, info["position_error"])
        assert not terminated
    assert worst < 0.015
    assert 0 < worst  # the physics is not the reference: a zero would mean we compared it to itself


@pytest.mark.parametrize(
    "pose, expected",
    [((-0.3, 0.0, 0.0), (0.3, 0.0, 0.0)),  # behind the reference: e_x > 0
     ((0.0, -0.5, 0.0), (0.0, 0.5, 0.0)),  # to its right: the reference is on the left, e_y > 0
     ((0.0, 0.0, -0.2), (0.0, 0.0, 0.2)),  # heading clockwise of it: e_theta > 0
     ((0.0, -0.5, math.pi / 2), (0.5, 0.0, -math.pi / 2))],  # facing +y, 0.5 m short: ahead
)  # fmt: skip
def test_observation_errors_are_in_the_body_frame(pose, expected):
    environment = track.TrackEnv(random_start=False, start_noise=(0.0, 0.0))
    observation, _ = environment.reset(options={"pose": pose})
    np.testing.assert_allclose(observation[:3], expected, atol=1e-3)  # 1 mm: the settling sink


def test_a_ramped_hold_env_follows_the_reference_too():
    """As the feed-forward test, with each action ramped over its period: the ramp reaches the
    action only at the period's end, so the command lags the reference by half a period (10 ms)
    while it accelerates: 9.0 mm after the 1 m/s start, 16.1 mm worst over the first 10 s
    (measured). Under the former implicitfast integrator the contact's forward creep (9 ms x V,
    docs/contact_model.md) cancelled that lag to 3.8 mm. Bound 2.5 cm: catches a hold that
    never reaches its action (a full period's lag: about 3 cm) or a ramp from zero."""
    environment = track.TrackEnv(
        action="twist", hold="ramp", random_start=False, start_noise=(0.0, 0.0)
    )
    observation, _ = environment.reset()
    worst = 0.0
    for _ in range(500):
        observation, _, terminated, _, info = environment.step(observation[5:7].copy())
        worst = max(worst, info["position_error"])
        assert not terminated
    assert 0 < worst < 0.025


def test_rgb_array_has_the_configured_size():
    environment = gym.make(track.ENV_ID, render_mode="rgb_array", width=96, height=64)
    environment.reset(seed=0)
    frame = environment.render()
    environment.close()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # a scene, not a blank buffer


@pytest.mark.parametrize(
    "action, match",
    [
        (np.array([np.nan, 0.0]), "must be finite"),
        (np.array([1.0, 2.0, 3.0]), r"shape \(2,\)"),
        ([[1.0, 1.0]], r"shape \(2,\)"),
    ],
)
def test_bad_actions_are_value_errors(env, action, match):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


def test_seeded_randomisation():
    environment = track.TrackEnv(start_noise=(0.5, 0.2), friction_range=(0.3, 1.0))
    first, info_first = environment.reset(seed=7)
    again, info_again = environment.reset(seed=7)
    other, info_other = environment.reset(seed=8)
    assert np.array_equal(first, again) and info_first["friction"] == info_again["friction"]
    assert not np.array_equal(first, other)
    assert 0.3 <= info_other["friction"] <= 1.0
    assert 0 < info_first["position_error"] <= 0.5 * np.sqrt(2) + 0.01  # + the settling sink
    plain = track.TrackEnv(random_start=False, start_noise=(0.0, 0.0))
    assert np.array_equal(plain.reset(seed=1)[0], plain.reset(seed=2)[0])  # turned off


def test_bad_options_name_themselves():
    with pytest.raises(ValueError, match="action must be one of"):
        track.TrackEnv(action="torque")
    with pytest.raises(ValueError, match="vehicle must be one of paper, indoor"):
        track.TrackEnv(vehicle="tank")
    with pytest.raises(ValueError, match=r"start_noise\[0\]"):
        track.TrackEnv(start_noise=(-1.0, 0.0))
    with pytest.raises(ValueError, match="render_mode"):
        track.TrackEnv(render_mode="window")


def test_the_readme_gym_example_runs():
    import pathlib
    import re

    readme = (pathlib.Path(__file__).parents[1] / "README.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- gym-example -->\n```python\n(.*?)```", readme, re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["env"].spec.id == track.ENV_ID
    assert not namespace["terminated"] and not namespace["truncated"]
    # one period on the reference's twist from a start offset of at most 5 cm in x and y
    assert namespace["info"]["position_error"] < 0.05 * np.sqrt(2) + 0.01
    assert namespace["env"].render().shape == (240, 320, 3)


def test_friction_is_randomised_in_place_without_compiling_a_model_per_reset():
    environment = track.TrackEnv(friction_range=(0.3, 1.0))
    model = environment.stepper.vehicle.model
    wheels = environment._wheel_geoms
    for seed in range(20):
        _, info = environment.reset(seed=seed)
        assert environment.stepper.vehicle.model is model  # one compiled model, reused
        assert np.all(model.geom_friction[wheels, 0] == info["friction"])


def test_indoor_robot_on_a_scaled_program():
    """The car-sized stadium is refused on the indoor robot (its servos reach 0.22 m/s), with
    the hint; the built-in by name is scaled to it (lengths x 0.08 / 1.8, speeds to a third of
    its range), passes check_env and keeps its observations in the space."""
    from twowheel_mj.analytic.programs import stadium

    with pytest.raises(ValueError, match="beyond the wheel servo range.*programs.scaled"):
        track.TrackEnv(stadium(half_width=0.080), vehicle="indoor")
    environment = track.TrackEnv("stadium", vehicle="indoor")
    assert environment.program.half_width == 0.080
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=NORMALISE_ADVICE)
        check_env(environment, skip_render_check=True)
    environment.action_space.seed(0)
    environment.reset(seed=0)
    for _ in range(500):
        observation, _, terminated, truncated, _ = environment.step(
            environment.action_space.sample()
        )
        assert environment.observation_space.contains(observation)
        if terminated or truncated:  # random full-range jumps bounce this light robot off
            environment.reset()


# RescaleAction, given Python floats as users give them, builds its float32 box from float64
# bounds and gymnasium warns about its own cast; nothing of ours is lowered.
@pytest.mark.filterwarnings("ignore:.*precision lowered by casting to float32")
def test_rescaled_actions_at_the_edge_are_accepted():
    """``RescaleAction`` maps 1.0 to high * (1 + ulp): the edge, not outside the box, even in
    strict mode."""
    environment = gym.wrappers.RescaleAction(
        gym.make(track.ENV_ID, action="twist", strict=True), -1.0, 1.0
    )
    environment.reset(seed=0)
    *_, info = environment.step(np.array([1.0, 1.0]))
    assert info["fault"] is None
    with pytest.raises(ValueError, match="outside the action space"):
        environment.step(np.array([1.001, 0.0]))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"friction_range": 0.5}, r"friction_range must be \(low, high\)"),
        ({"friction_range": (0.3, 0.5, 0.9)}, r"friction_range must be \(low, high\)"),
        ({"friction_range": (0.5, 0.3)}, r"friction_range\[1\]"),
        ({"width": "x"}, "width"),
        ({"height": 5000}, "height 5000 px exceeds"),
        ({"camera": "nope"}, "camera must be 'follow' or a camera of the scene"),
        ({"control_period": 0.6}, "control_period spans 0.6 s"),
        ({"hold": "cubic"}, "hold must be one of"),
    ],
)
def test_bad_construction_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        track.TrackEnv(**kwargs)


@pytest.mark.parametrize(
    "options, match",
    [
        ({"pose": "abc"}, r"options\['pose'\] must be"),
        ({"pose": (0.0, "x", 0.0)}, r"options\['pose'\]\[1\]"),
        ({"begin": 1}, "options may hold only 'pose' and 'start'"),
        ({"start": 10**6}, r"options\['start'\] must be a period before the end"),
    ],
)
def test_bad_reset_options_are_named(options, match):
    with pytest.raises(ValueError, match=match):
        track.TrackEnv().reset(options=options)


@pytest.mark.parametrize("action", [["1", "2"], [True, False], [None, 0.0]])
def test_actions_that_are_not_numbers_are_refused(env, action):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[0\]"):
        env.step(action)


# The conventions and the reward (each test names the bug planted to see it fail) -----


@pytest.mark.parametrize("first", ["twowheel_mj", "gymnasium", "twowheel_mj.analytic.programs"])
def test_registration_does_not_depend_on_import_order(first):
    """In a fresh interpreter, twowheel_mj (or a submodule, to scale a program) imported before
    or after gymnasium registers the id, with neither MuJoCo nor the environment loaded, and the
    spec carries max_episode_steps and the vector entry point. (Planted: the registration call
    taken out of twowheel_mj/__init__.py: 'twowheel_mj' first failed with NamespaceNotFound.)"""
    second = "gymnasium" if first != "gymnasium" else "twowheel_mj"
    code = (
        f"import sys, {first}, {second}\n"
        "import gymnasium as gym\n"
        "assert 'mujoco' not in sys.modules, 'registering loaded mujoco'\n"
        "spec = gym.spec('twowheel_mj/Track-v0')\n"
        "from twowheel_mj.control.registration import MAX_EPISODE_STEPS\n"
        "assert spec.max_episode_steps == MAX_EPISODE_STEPS, spec.max_episode_steps\n"
        "assert spec.vector_entry_point.endswith('TrackVectorEnv')\n"
        "env = gym.make('twowheel_mj/Track-v0')\n"
        "print(type(env.unwrapped).__name__)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "TrackEnv"


def _episode_return(reward: str, policy: str) -> tuple[float, int, bool]:
    """Return, length and whether it terminated, on the stadium from its start: ``"stays"``
    drives the reference's own twist from 20 cm to the left of the path (a constant 20 cm error,
    well over the 5.5 cm at which the legacy reward preferred leaving); ``"leaves"`` reverses at
    full speed."""
    environment = track.TrackEnv(action="residual", reward=reward, random_start=False,
                                 start_noise=(0.0, 0.0))  # fmt: skip
    environment.reset(options={"pose": (0.0, 0.2, 0.0)})
    action = np.zeros(2, np.float32) if policy == "stays" else np.array([-1e6, 0.0], np.float32)
    total, steps = 0.0, 0
    while True:
        *_, reward_, terminated, truncated, info = environment.step(action)
        total += reward_
        steps += 1
        if terminated or truncated:
            return total, steps, terminated


def test_staying_on_the_path_scores_above_leaving_it():
    """On one fixed episode the policy that stays on the path (20 cm off it) earns more than the
    one that leaves; under the legacy reward it was the other way round, which is why it is no
    longer the default. Measured: tracking 327.9 (stays, 2428 steps) against -98.2 (leaves,
    terminated after 44 steps); legacy -486.6 against -22.6. (Planted: the tracking term as
    -error / position_scale, negative like the legacy one: the leaver scored above.)"""
    stays, length, stays_terminated = _episode_return("tracking", "stays")
    leaves, _, leaves_terminated = _episode_return("tracking", "leaves")
    assert not stays_terminated and length == track.TrackEnv().n_periods
    assert leaves_terminated
    assert stays > leaves + 100  # the penalty alone is 100; measured margin 426
    legacy_stays, *_ = _episode_return("legacy", "stays")
    legacy_leaves, *_ = _episode_return("legacy", "leaves")
    assert legacy_leaves > legacy_stays  # the finding, kept under its own name


@pytest.mark.parametrize("action", ["wheels", "twist", "residual"])
@pytest.mark.parametrize("normalize", [False, True])
def test_spaces_and_observations_are_float32(action, normalize):
    """(Planted: the observation built as float64: the dtype assertions failed.)"""
    environment = track.TrackEnv(action=action, normalize=normalize)
    assert environment.observation_space.dtype == np.float32
    assert environment.action_space.dtype == np.float32
    if action == "residual" or normalize:
        assert np.all(environment.action_space.high == 1) and np.all(
            environment.action_space.low == -1
        )
    observation, _ = environment.reset(seed=0)
    assert observation.dtype == np.float32 and environment.observation_space.contains(observation)
    observation, *_ = environment.step(environment.action_space.sample())
    assert observation.dtype == np.float32 and environment.observation_space.contains(observation)


def test_default_resets_vary_with_the_seed_and_repeat_with_it():
    """Seeded resets start at a random period along the path with a small pose offset; the same
    seed gives the same start; random_start=False and start_noise=(0, 0) give one start for all.
    (Planted: both defaults off, as before the issue: the five seeds gave one start.)"""
    environment = track.TrackEnv()
    starts = [environment.reset(seed=seed) for seed in range(5)]
    times = {info["time"] for _, info in starts}
    assert len(times) == 5  # five different periods along the stadium's 2428
    assert len({observation.tobytes() for observation, _ in starts}) == 5
    again, info = environment.reset(seed=3)
    assert np.array_equal(again, starts[3][0]) and info == starts[3][1]
    for observation, info in starts:  # on the path: the offset is at most 5 cm x sqrt(2)
        assert info["position_error"] < 0.05 * np.sqrt(2) + 0.01
        assert abs(observation[3] - observation[5]) < 0.05  # moving as the reference does there
    fixed = track.TrackEnv(random_start=False, start_noise=(0.0, 0.0))
    assert len({fixed.reset(seed=seed)[0].tobytes() for seed in range(3)}) == 1


@pytest.mark.parametrize(
    "kwargs, outside, edge",
    [({"action": "wheels"}, [100.0, -100.0], None),  # None: the box's own corner
     ({"action": "twist", "normalize": True}, [5.0, -3.0], [1.0, -1.0]),
     ({"action": "residual"}, [-2.0, 7.0], [-1.0, 1.0])],
)  # fmt: skip
def test_actions_outside_the_box_are_clipped_unless_strict(kwargs, outside, edge):
    """An action outside the box steps exactly as its clipped value does; strict=True refuses
    it. (Planted: the clip removed: the wheels' 100 m/s reached the stepper, which refused it.)"""
    runs = []
    for action in (outside, edge):
        environment = track.TrackEnv(**kwargs, random_start=False, start_noise=(0.0, 0.0))
        if action is None:
            action = environment.action_space.high * np.sign(outside)
        environment.reset(seed=0)
        runs.append(environment.step(np.array(action, np.float32))[0])
    np.testing.assert_array_equal(runs[0], runs[1])
    strict = track.TrackEnv(**kwargs, strict=True)
    strict.reset(seed=0)
    with pytest.raises(ValueError, match="outside the action space"):
        strict.step(np.array(outside, np.float32))


def test_info_keys_are_the_same_at_reset_and_step_and_the_terms_sum_to_the_reward():
    """(Planted: the terminal penalty left out of the returned reward: the sums differed on the
    terminating step.)"""
    environment = track.TrackEnv(action="residual")
    _, info = environment.reset(seed=1)
    assert list(info) == list(track.INFO_KEYS)
    assert environment.dt == environment.control_period == 0.02
    ended = False
    while not ended:  # reverse at full speed: off the path in a few steps
        _, reward, terminated, truncated, info = environment.step(np.array([-1.0, 0.0], np.float32))
        ended = terminated or truncated
        assert list(info) == list(track.INFO_KEYS)
        terms = info["reward_tracking"] + info["reward_effort"] + info["reward_terminal"]
        assert reward == pytest.approx(terms, abs=1e-12)
    assert terminated and info["reward_terminal"] == -environment.terminal_penalty


def test_residual_zero_is_the_reference_twist():
    """A zero residual drives the feed-forward: within centimetres of the path, as the twist
    test above (measured 5.7 mm at worst over 10 s; bound 1.5 cm)."""
    environment = track.TrackEnv(action="residual", random_start=False, start_noise=(0.0, 0.0))
    environment.reset()
    worst = 0.0
    for _ in range(500):
        *_, terminated, _, info = environment.step(np.zeros(2, np.float32))
        worst = max(worst, info["position_error"])
        assert not terminated
    assert 0 < worst < 0.015


def test_frames_draw_the_reference_path_and_the_target(monkeypatch):
    """The path (blue lines) and the target (an orange sphere) are drawn into the frame.
    (Planted: `_draw_reference` returning at once: no blue pixels.)"""
    environment = track.TrackEnv(render_mode="rgb_array", width=160, height=120)
    environment.reset(seed=0)
    frame = environment.render().astype(int)
    blue = (frame[..., 2] > 150) & (frame[..., 0] < 80)
    monkeypatch.setattr(track.TrackEnv, "_draw_reference", lambda self, scene: None)
    bare = environment.render().astype(int)
    bare_blue = (bare[..., 2] > 150) & (bare[..., 0] < 80)
    environment.close()
    assert blue.sum() > 50 + bare_blue.sum()  # measured 843 in a 160 x 120 frame


def test_human_rendering_without_a_display_is_refused_in_one_line(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match="needs a display") as refused:
        gym.make(track.ENV_ID, render_mode="human")
    assert "\n" not in str(refused.value)


def test_make_vec_gives_the_episodes_sync_vector_env_gives():
    """The vector entry point steps the same episodes as SyncVectorEnv, bit for bit, resets
    included (random actions, 3 environments, 300 steps: several episodes end and restart)."""
    kwargs = {"num_envs": 3, "action": "twist", "normalize": True}
    ours = gym.make_vec(track.ENV_ID, **kwargs)
    sync = gym.make_vec(track.ENV_ID, vectorization_mode="sync", **kwargs)
    assert type(ours).__name__ == "TrackVectorEnv"
    first, _ = ours.reset(seed=5)
    np.testing.assert_array_equal(first, sync.reset(seed=5)[0])
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(300):
        actions = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        a, b = ours.step(actions), sync.step(actions)
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        for key in ("position_error", "reward_tracking", "time"):
            np.testing.assert_array_equal(a[4][key], b[4][key])
        ends += int(np.sum(a[2] | a[3]))
    assert ends >= 1
    ours.close()
    sync.close()
