"""The one family of argument converters (bindings/arguments.hpp, bound as _core.as_*).

What each converter accepts (and what it gives back) and what it refuses, with a value of each
kind a caller may pass; then the same contract through the bindings that use them (a numpy
scalar is a number, a strided or float32 array is an array, and the results are the same as
with plain floats).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import smoothstack as ss
from smoothstack import _convert, _core
from smoothstack.exceptions import InvalidInputError

REALS = [
    (0.25, 0.25),
    (3, 3.0),
    (-(2**53), -(2.0**53)),
    (np.float64(0.5), 0.5),
    (np.float32(0.5), 0.5),
    (np.int64(7), 7.0),
    (np.uint8(200), 200.0),
    (np.array(1.5), 1.5),
    (math.inf, math.inf),
]
NOT_REALS = [True, False, np.bool_(True), "0.3", b"0.3", None, [0.3], (0.3,), 1j, np.array([1.0])]
NOT_REALS += [np.complex128(1.0), np.array(1 + 0j), object(), 10**400]


def _id(value) -> str:
    """repr without a memory address: pytest-xdist needs the same test ids in each process."""
    return re.sub(r" at 0x[0-9a-f]+", "", repr(value))


@pytest.mark.parametrize(("value", "expected"), REALS, ids=_id)
def test_as_real_accepts_numbers(value, expected):
    out = _core.as_real(value, "x")
    assert type(out) is float and out == expected


@pytest.mark.parametrize("value", NOT_REALS, ids=_id)
def test_as_real_refuses_everything_else(value):
    with pytest.raises(InvalidInputError, match="^x "):
        _core.as_real(value, "x")


@given(st.floats(allow_nan=False))
def test_as_real_is_the_identity_on_floats(x):
    assert _core.as_real(x, "x") == x and _core.as_real(np.float64(x), "x") == x


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (3, 3),
        (3.0, 3),
        (np.int32(-4), -4),
        (np.float64(2.0), 2),
        (np.array(5), 5),
        (2**63 - 1,) * 2,
    ],
    ids=_id,
)
def test_as_integer_accepts_integral_numbers(value, expected):
    out = _core.as_integer(value, "n")
    assert type(out) is int and out == expected


@pytest.mark.parametrize(
    "value",
    [2.5, math.nan, math.inf, True, "3", None, [3], 2**63, -(2**63) - 1, np.uint64(2**64 - 1)],
)
def test_as_integer_refuses_the_rest(value):
    with pytest.raises(InvalidInputError, match="^n "):
        _core.as_integer(value, "n")


def test_as_integer_bounds():
    assert _core.as_integer(0, "n", minimum=0) == 0
    with pytest.raises(InvalidInputError, match="n must be >= 1"):
        _core.as_integer(0, "n", minimum=1)
    with pytest.raises(InvalidInputError, match="n must be <= 2"):
        _core.as_integer(3, "n", maximum=2)


def test_as_flag_and_as_name():
    assert _core.as_flag(True, "f") is True and _core.as_flag(np.bool_(False), "f") is False
    for value in (1, 0, "yes", None, np.array([True])):
        with pytest.raises(InvalidInputError, match="f must be True or False"):
            _core.as_flag(value, "f")
    assert _core.as_name("tool", "name") == "tool"
    for value in ("", None, 3, b"tool", ["tool"]):
        with pytest.raises(InvalidInputError, match="name must be a non-empty string"):
            _core.as_name(value, "name")


def test_as_array_gives_c_contiguous_float64_and_no_copy_of_one():
    exact = np.arange(6.0)
    assert _core.as_array(exact, "a") is exact
    strided = np.arange(12.0)[::2]
    for value in ([0, 1, 2], np.arange(3, dtype=np.int16), np.arange(3, dtype=np.float32), strided):
        out = _core.as_array(value, "a", 1)
        assert out.dtype == np.float64 and out.flags.c_contiguous
        np.testing.assert_array_equal(out, np.asarray(value, dtype=np.float64))
    assert _core.as_array([[1, 2]], "J", 2).shape == (1, 2)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        (["0"] * 3, "array of numbers"),
        ([True, False], "array of numbers"),
        (np.zeros(3, complex), "must be real"),
        (np.array([1, None], dtype=object), "array of numbers"),
        ("abc", "numeric array"),
        (None, "numeric array"),
        ([[1, 0], [0, 1, 0]], "numeric array"),
        (np.zeros((2, 2)), "must be 1-D"),
    ],
    ids=_id,
)
def test_as_array_refuses(value, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        _core.as_array(value, "a", 1)


def test_convert_is_the_bindings_converters():
    assert _convert.real is _core.as_real and _convert.integer is _core.as_integer
    assert _convert.name is _core.as_name and _convert.boolean is _core.as_flag
    assert _convert.real_array is _core.as_array


def _two_task_stack(**settings):
    stack = ss.Stack(3, duration=0.05, **settings)
    stack.push(ss.LinearTask("a", np.eye(3)[:1], [1.0]))
    stack.insert(ss.LinearTask("b", np.eye(3)[1:], [0.5, -1.0]), 0)
    return stack


def test_numpy_scalars_and_arrays_give_the_same_control_as_floats():
    plain, numpy_ = _two_task_stack(max_events=100), _two_task_stack(max_events=np.int64(100))
    dt = 2.0**-7  # exact in float32
    for _ in range(30):
        np.testing.assert_array_equal(plain.step(dt), numpy_.step(np.float32(dt)))
    solver = ss.HierarchicalSolver(3)
    levels = [(np.eye(3)[:2], [1.0, 2.0]), (np.eye(3)[[0, 2]].astype(np.float32), np.array([2, 2]))]
    exact = solver.solve([(np.asarray(J, float), np.asarray(r, float)) for J, r in levels])
    np.testing.assert_array_equal(solver.solve(levels), exact)
    np.testing.assert_array_equal(exact, [1.0, 2.0, 2.0])  # Section III's q̇[1|2]


def test_a_strided_configuration_is_read_as_its_values():
    robot = ss.Robot.from_example("ur5")
    buffer = np.zeros(2 * robot.nq)
    buffer[::2] = robot.q0
    np.testing.assert_array_equal(
        robot.integrate(buffer[::2], np.ones(robot.nv), 0.1),
        robot.integrate(robot.q0.copy(), np.ones(robot.nv), 0.1),
    )


# ----------------------------------------------------------------------------- torque level


@pytest.fixture(scope="module")
def talos():
    robot = ss.Robot.from_example("talos")
    d = ss.InverseDynamics(robot)
    d.add_contact("left", "left_sole_link")
    d.compute(robot.q0, np.zeros(robot.nv))
    return robot, d


TARGET = "ss.FrameAccelerationTarget(kp=1.0)"
BAD_TORQUE_CALLS = [
    "ss.InverseDynamics(None)",
    "ss.InverseDynamics(d)",
    "d.add_contact(3, 'left_sole_link')",
    "d.add_contact('right', None)",
    "d.remove_contact(['left'])",
    "d.contact(None)",
    "d.set_force_reference('left', ['0'] * 6)",
    "d.compute(['0'] * d.nv, np.zeros(d.nv))",
    "d.compute(robot.q0, None)",
    "d.torque('x')",
    "d.effort_excess(np.zeros(d.na, complex))",
    "ss.FrameAccelerationTarget(kp='1')",
    "ss.FrameAccelerationTarget(kd=True)",
    "ss.FrameAccelerationTarget(velocity=np.zeros(5))",
    "ss.FrameAccelerationTarget(placement=np.eye(3))",
    "ss.FloatingBaseTask(None, d)",
    "ss.FloatingBaseTask('fb', robot)",
    "ss.ContactTask('c', d, 3)",
    "ss.ZeroForceTask('', d, 'left')",
    f"ss.FrameAccelerationTask('h', d, 'arm_left_7_link', {TARGET}, mask='xyz')",
    f"ss.FrameAccelerationTask('h', d, 'arm_left_7_link', {TARGET}, mask=[1, 0, 0, 0, 0, 0])",
    "ss.FrameAccelerationTask('h', d, 'arm_left_7_link', None)",
    f"ss.RelativeFrameAccelerationTask('r', d, 'arm_left_7_link', None, {TARGET})",
    "ss.ComAccelerationTask('com', d, kp='3')",
    "ss.ComAccelerationTask('com', d, position=[0.0, 0.0])",
    "ss.ComAccelerationTask('com', d, mask=None)",
    "ss.PostureAccelerationTask('p', d, kp=True)",
    "ss.PostureAccelerationTask('p', d, joints='arm_left_1_joint')",
    "ss.PostureAccelerationTask('p', d, joints=[3])",
    "ss.ForceRegularisationTask('f', None)",
]


@pytest.mark.parametrize("call", BAD_TORQUE_CALLS)
def test_the_torque_level_refuses_bad_arguments_with_invalid_input(talos, call):
    robot, d = talos
    with pytest.raises(InvalidInputError):
        eval(call, {"ss": ss, "np": np, "d": d, "robot": robot})


def test_a_refused_setter_leaves_the_task_as_it_was(talos):
    com = ss.ComAccelerationTask("com", talos[1], kp=2.0, kd=1.0)
    for gains in (("3", 1.0), (True, 1.0), (1.0, None)):
        with pytest.raises(InvalidInputError):
            com.set_gains(*gains)
        assert (com.kp, com.kd) == (2.0, 1.0)
    target = ss.FrameAccelerationTarget(kp=1.0)
    with pytest.raises(InvalidInputError):
        target.kp = True
    with pytest.raises(InvalidInputError):
        target.velocity = ["a"] * 6
    assert target.kp == 1.0 and not target.velocity.any()
