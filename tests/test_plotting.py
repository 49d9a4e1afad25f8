"""Tests of planar3dof.plotting: the drawn data, units and labels, and the saved files."""

import ast
import math
import re
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from PIL import Image  # noqa: E402

from planar3dof import Arm  # noqa: E402
from planar3dof.plotting import (  # noqa: E402
    CARTESIAN_COLORS,
    JOINT_COLORS,
    draw_arm,
    plot_energy,
    plot_errors,
    plot_joint_angles,
    plot_joint_velocities,
    plot_stroboscopic,
    plot_tcp_orientation,
    plot_tcp_position,
    plot_torques,
    save_figure,
    task_figure,
    update_arm,
)
from strategies import arms, joint_angles, random_arm  # noqa: E402

FAST = settings(max_examples=15, deadline=None)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def axes():
    return plt.figure().add_subplot()


def motion(n=50, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, n)
    q = rng.uniform(-np.pi, np.pi, 3) + np.outer(np.sin(t), rng.uniform(-1, 1, 3))
    return t, q


def direction(u, v):
    return np.array([u, v]) / math.hypot(u, v)


# ---------------------------------------------------------------------------- draw_arm


@FAST
@given(arm=arms, q=joint_angles)
def test_draw_arm_plots_the_joint_positions(arm, q):
    art = draw_arm(axes(), arm, q)
    points = arm.joint_positions(q)
    np.testing.assert_allclose(np.column_stack(art.links.get_data()), points, atol=1e-12)
    np.testing.assert_allclose(np.column_stack(art.joints.get_data()), points[:3], atol=1e-12)
    np.testing.assert_allclose(np.column_stack(art.tcp.get_data()), points[3:], atol=1e-12)
    # the TCP drawn where the forward kinematics puts it (a second route to the same point)
    np.testing.assert_allclose(points[3], arm.forward_kinematics(q)[:2], atol=1e-12)
    plt.close("all")


@FAST
@given(arm=arms, q=joint_angles)
def test_tcp_frame_x_axis_runs_along_the_last_link_and_y_is_a_left_turn(arm, q):
    art = draw_arm(axes(), arm, q)
    points = arm.joint_positions(q)
    np.testing.assert_allclose(art.frame.get_offsets(), [points[3], points[3]], atol=1e-12)
    ex = direction(art.frame.U[0], art.frame.V[0])
    ey = direction(art.frame.U[1], art.frame.V[1])
    link3 = (points[3] - points[2]) / arm.params.l[2]
    np.testing.assert_allclose(ex, link3, atol=1e-9)
    np.testing.assert_allclose(ey, [-link3[1], link3[0]], atol=1e-9)
    # the same direction as the orientation phi of the forward kinematics
    phi = arm.forward_kinematics(q)[2]
    np.testing.assert_allclose(ex, [math.cos(phi), math.sin(phi)], atol=1e-9)
    assert math.hypot(art.frame.U[0], art.frame.V[0]) == pytest.approx(
        math.hypot(art.frame.U[1], art.frame.V[1]))
    plt.close("all")


def test_tcp_frame_of_the_stretched_arm_points_along_x():
    art = draw_arm(axes(), Arm(), [0.0, 0.0, 0.0])
    assert art.frame.U[0] > 0 and art.frame.V[0] == pytest.approx(0.0, abs=1e-15)
    assert art.frame.U[1] == pytest.approx(0.0, abs=1e-15) and art.frame.V[1] > 0
    assert [t.get_text() for t in art.frame_labels] == ["x", "y"]
    # folded back by pi at joint 1: TCP frame x axis points along -x
    art = draw_arm(axes(), Arm(), [math.pi, 0.0, 0.0])
    assert art.frame.U[0] < 0


def test_draw_arm_without_frame_and_options():
    ax = axes()
    art = draw_arm(ax, Arm(), [0.1, 0.2, 0.3], frame=False, color="red", alpha=0.5, label="arm")
    assert art.frame is None and art.frame_labels == []
    assert to_hex(art.links.get_color()) == "#ff0000"
    assert art.links.get_alpha() == 0.5
    assert art.links.get_label() == "arm"
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert ax.get_aspect() == 1.0


def test_target_point_and_pose_are_drawn_where_requested():
    arm = random_arm(3)
    art = draw_arm(axes(), arm, [0.3, -0.4, 0.2], target=[0.4, 0.7])
    np.testing.assert_allclose(np.column_stack(art.target.get_data()), [[0.4, 0.7]])
    assert art.target_heading is None

    phi_d = np.deg2rad(35.0)
    ax = axes()
    art = draw_arm(ax, arm, [0.3, -0.4, 0.2], target=[0.93, 0.19, phi_d])
    np.testing.assert_allclose(np.column_stack(art.target.get_data()), [[0.93, 0.19]])
    np.testing.assert_allclose(art.target_heading.get_offsets(), [[0.93, 0.19]])
    heading = direction(art.target_heading.U[0], art.target_heading.V[0])
    np.testing.assert_allclose(heading, [math.cos(phi_d), math.sin(phi_d)], atol=1e-12)
    # the target is inside the view even if it is far from the arm
    art = draw_arm(ax, arm, [0.3, -0.4, 0.2], target=[5.0, -4.0])
    ax.figure.canvas.draw()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x0 < 5.0 < x1 and y0 < -4.0 < y1


def test_update_arm_moves_every_moving_part():
    arm = random_arm(5)
    art = draw_arm(axes(), arm, [0.0, 0.0, 0.0])
    q = np.array([0.7, -1.1, 2.0])
    update_arm(art, arm, q)
    fresh = draw_arm(axes(), arm, q)
    np.testing.assert_allclose(np.column_stack(art.links.get_data()), arm.joint_positions(q))
    np.testing.assert_allclose(art.frame.get_offsets(), fresh.frame.get_offsets())
    np.testing.assert_allclose(art.frame.U, fresh.frame.U)
    np.testing.assert_allclose(art.frame.V, fresh.frame.V)
    for moved, drawn in zip(art.frame_labels, fresh.frame_labels):
        np.testing.assert_allclose(moved.get_position(), drawn.get_position())


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"q": [0.0, 1.0]}, "q"), ({"q": [0.0, np.nan, 1.0]}, "q"),
     ({"target": [1.0, 2.0, 3.0, 4.0]}, "target"), ({"target": [np.inf, 0.0]}, "target"),
     ({"alpha": 1.5}, "alpha"), ({"ax": "not axes"}, "ax"), ({"arm": object()}, "arm")],
)
def test_draw_arm_rejects_bad_input_naming_the_argument(kwargs, name):
    args = {"ax": axes(), "arm": Arm(), "q": [0.0, 0.0, 0.0], **kwargs}
    ax, arm, q = args.pop("ax"), args.pop("arm"), args.pop("q")
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        draw_arm(ax, arm, q, **args)


# ---------------------------------------------------------------------------- stroboscopic


def test_stroboscopic_draws_evenly_spaced_configurations_fading_in():
    arm = random_arm(1)
    t, q = motion(101)
    ax = axes()
    art = plot_stroboscopic(ax, arm, q, n=5, target=[0.5, 0.5], title="Task 2", t=t)
    np.testing.assert_array_equal(art.indices, [0, 25, 50, 75, 100])
    for drawn, i in zip(art.arms, art.indices):
        np.testing.assert_allclose(np.column_stack(drawn.links.get_data()),
                                   arm.joint_positions(q[i]))
    alphas = [drawn.links.get_alpha() for drawn in art.arms]
    assert np.all(np.diff(alphas) > 0) and alphas[-1] == 1.0
    np.testing.assert_allclose(np.column_stack(art.path.get_data()),
                               arm.forward_kinematics(q)[:, :2])
    assert [d.frame is not None for d in art.arms] == [False] * 4 + [True]
    legend = [x.get_text() for x in ax.get_legend().get_texts()]
    assert legend == ["TCP path", "start (t = 0.00 s)", "end (t = 2.00 s)", "target"]
    assert ax.get_title() == "Task 2"


def test_stroboscopic_with_few_samples_and_bad_n():
    arm = Arm()
    q = np.zeros((3, 3))
    art = plot_stroboscopic(axes(), arm, q, n=8)
    np.testing.assert_array_equal(art.indices, [0, 1, 2])
    with pytest.raises(ValueError, match="^n "):
        plot_stroboscopic(axes(), arm, q, n=1)
    with pytest.raises(ValueError, match="^q "):
        plot_stroboscopic(axes(), arm, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="^q has 3 samples but t has 4"):
        plot_stroboscopic(axes(), arm, q, t=np.arange(4.0))


# ---------------------------------------------------------------------------- time series


def test_joint_angles_are_shown_in_degrees_with_units_and_legend():
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([[0.0, 0.0, 0.0], [np.pi / 2, -np.pi / 4, np.pi], [0.1, 0.2, 0.3]])
    ax = axes()
    lines = plot_joint_angles(ax, t, q)
    assert len(lines) == 3
    np.testing.assert_allclose([line.get_ydata()[1] for line in lines], [90.0, -45.0, 180.0])
    for i, line in enumerate(lines):
        np.testing.assert_allclose(line.get_xdata(), t)
        np.testing.assert_allclose(line.get_ydata(), np.rad2deg(q[:, i]))
    assert ax.get_ylabel() == "joint angle [deg]"
    assert ax.get_xlabel() == "time [s]"
    assert [x.get_text() for x in ax.get_legend().get_texts()] == ["$q_1$", "$q_2$", "$q_3$"]
    assert ax.xaxis.get_gridlines()[0].get_visible()


def test_joint_velocities_in_degrees_per_second():
    t, q = motion()
    dq = np.gradient(q, t, axis=0)
    ax = axes()
    lines = plot_joint_velocities(ax, t, dq)
    for i, line in enumerate(lines):
        np.testing.assert_allclose(line.get_ydata(), np.rad2deg(dq[:, i]))
    assert ax.get_ylabel() == "joint velocity [deg/s]"
    assert "dot" in ax.get_legend().get_texts()[0].get_text()


def test_torques_in_newton_metres_with_custom_labels():
    t, tau = motion()
    ax = axes()
    lines = plot_torques(ax, t, tau)
    for i, line in enumerate(lines):
        np.testing.assert_allclose(line.get_ydata(), tau[:, i])  # no conversion
    assert ax.get_ylabel() == "joint torque [N m]"
    assert [x.get_text() for x in ax.get_legend().get_texts()] == [
        r"$\tau_1$", r"$\tau_2$", r"$\tau_3$"]
    ax = axes()
    plot_torques(ax, t, tau, labels=["shoulder", "elbow", "wrist"])
    assert [x.get_text() for x in ax.get_legend().get_texts()] == ["shoulder", "elbow", "wrist"]
    with pytest.raises(ValueError, match="^labels must have 3"):
        plot_torques(axes(), t, tau, labels=["a", "b"])


def test_joint_colours_are_the_same_in_every_joint_space_plot():
    t, q = motion()
    for plot in (plot_joint_angles, plot_joint_velocities, plot_torques):
        lines = plot(axes(), t, q)
        assert [to_hex(line.get_color()) for line in lines] == [c.lower() for c in JOINT_COLORS]


def test_reference_is_dashed_in_the_signal_colour_and_broadcast_if_constant():
    t, q = motion()
    q_d = np.array([0.5, -0.2, 1.0])
    ax = axes()
    lines = plot_joint_angles(ax, t, q, reference=q_d)
    assert len(lines) == 6
    for i in range(3):
        signal, ref = lines[i], lines[3 + i]
        assert ref.get_linestyle() == "--" and signal.get_linestyle() == "-"
        assert ref.get_color() == signal.get_color()
        np.testing.assert_allclose(ref.get_ydata(), np.full(len(t), np.rad2deg(q_d[i])))
    assert ax.get_legend().get_texts()[-1].get_text() == "desired"
    with pytest.raises(ValueError, match="^reference must have shape"):
        plot_joint_angles(axes(), t, q, reference=q_d[:2])
    ax = axes()
    plot_torques(ax, t, q, reference=q, reference_label="by differences")
    assert ax.get_legend().get_texts()[-1].get_text() == "by differences"


def test_pose_reference_converts_only_the_orientation_to_degrees():
    t, q = motion()
    x = Arm().forward_kinematics(q)
    x_d = np.array([0.93, 0.19, np.deg2rad(35.0)])
    lines = plot_tcp_position(axes(), t, x, reference=x_d, orientation=True)
    assert len(lines) == 6
    np.testing.assert_allclose([line.get_ydata()[0] for line in lines[3:]], [0.93, 0.19, 35.0])
    assert lines[5].axes is lines[2].axes  # phi and its reference on the twin axis


@pytest.mark.parametrize("plot", [plot_joint_angles, plot_joint_velocities, plot_torques])
def test_time_series_reject_mismatched_shapes_naming_the_argument(plot):
    t, q = motion(20)
    name = {"plot_joint_angles": "q", "plot_joint_velocities": "dq", "plot_torques": "tau"}
    name = name[plot.__name__]
    with pytest.raises(ValueError, match=rf"^{name} has 19 samples but t has 20"):
        plot(axes(), t, q[:-1])
    with pytest.raises(ValueError, match=rf"^{name} must have shape \(N, 3\)"):
        plot(axes(), t, q[:, :2])
    with pytest.raises(ValueError, match=r"^t must be a non-empty 1-D"):
        plot(axes(), t[:, None], q)
    with pytest.raises(ValueError, match=r"^t must be non-decreasing"):
        plot(axes(), t[::-1], q)
    bad = q.copy()
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match=rf"^{name} must be finite; .* \(5, 1\)"):
        plot(axes(), t, bad)


def test_tcp_position_and_orientation_on_a_twin_axis():
    arm = random_arm(2)
    t, q = motion()
    x = arm.forward_kinematics(q)
    ax = axes()
    lines = plot_tcp_position(ax, t, x, orientation=True)
    np.testing.assert_allclose(lines[0].get_ydata(), x[:, 0])
    np.testing.assert_allclose(lines[1].get_ydata(), x[:, 1])
    np.testing.assert_allclose(lines[2].get_ydata(), np.rad2deg(x[:, 2]))
    twin = lines[2].axes
    assert twin is not ax
    assert ax.get_ylabel() == "TCP position [m]"
    assert twin.get_ylabel().endswith("[deg]")
    assert [to_hex(line.get_color()) for line in lines] == [c.lower() for c in CARTESIAN_COLORS]
    assert [x.get_text() for x in ax.get_legend().get_texts()] == ["$x$", "$y$", r"$\varphi$"]

    lines = plot_tcp_position(axes(), t, x[:, :2], reference=[0.3, 0.4])
    assert len(lines) == 4
    with pytest.raises(ValueError, match="^orientation=True needs x"):
        plot_tcp_position(axes(), t, x[:, :2], orientation=True)
    with pytest.raises(ValueError, match="^x has"):
        plot_tcp_position(axes(), t[:-1], x)


def test_tcp_orientation_in_degrees():
    t = np.array([0.0, 1.0])
    ax = axes()
    lines = plot_tcp_orientation(ax, t, [np.pi / 6, -3 * np.pi], reference=np.pi / 4)
    np.testing.assert_allclose(lines[0].get_ydata(), [30.0, -540.0])  # not wrapped
    np.testing.assert_allclose(lines[1].get_ydata(), [45.0, 45.0])
    assert ax.get_ylabel() == r"TCP orientation $\varphi$ [deg]"
    with pytest.raises(ValueError, match="^phi"):
        plot_tcp_orientation(axes(), t, [0.0, 1.0, 2.0])


def test_errors_with_given_labels_units_and_iterations():
    k = np.arange(12)
    e = np.column_stack([0.5**k, 0.8**k])
    ax = axes()
    lines = plot_errors(ax, k, e, labels=["Newton", "transpose"], unit="m", quantity="|e|",
                        xlabel="iteration")
    np.testing.assert_allclose(lines[1].get_ydata(), 0.8**k)
    assert ax.get_ylabel() == "|e| [m]" and ax.get_xlabel() == "iteration"
    ax.figure.canvas.draw()
    ticks = ax.get_xticks()
    assert np.allclose(ticks, np.round(ticks))  # whole iteration numbers
    ax = axes()
    lines = plot_errors(ax, k, 0.5**k, labels="e", unit="deg")
    assert len(lines) == 1 and ax.get_ylabel() == "error [deg]"
    with pytest.raises(ValueError, match="^labels must have 2"):
        plot_errors(axes(), k, e, labels="e", unit="m")
    with pytest.raises(ValueError, match="^unit"):
        plot_errors(axes(), k, e, labels=["a", "b"], unit="")
    with pytest.raises(ValueError, match="^values has 12 samples but t has 11"):
        plot_errors(axes(), k[1:], e, labels=["a", "b"], unit="m")


def test_energy_total_defaults_to_the_sum():
    arm = random_arm(4)
    t, q = motion()
    dq = np.gradient(q, t, axis=0)
    T, U = arm.kinetic_energy(q, dq), arm.potential_energy(q)
    ax = axes()
    kinetic, potential, total = plot_energy(ax, t, T, U)
    np.testing.assert_allclose(total.get_ydata(), T + U)
    np.testing.assert_allclose(kinetic.get_ydata(), T)
    assert ax.get_ylabel() == "energy [J]"
    lines = plot_energy(axes(), t, T, U, total=np.zeros_like(T))
    np.testing.assert_allclose(lines[2].get_ydata(), 0.0)
    with pytest.raises(ValueError, match="^potential has"):
        plot_energy(axes(), t, T, U[:-1])


# ---------------------------------------------------------------------------- label style

ROOT = Path(__file__).resolve().parents[1]

# a unit in round brackets after a space (or at the start): "time (s)", "(N m)", "(rad/s)",
# "(mN m)", "(m$^2$)", "(1/s)", "(-)"; not "q(t)", "g(q)", "settling time(s)", "eq. (15)" or
# "(t = 0.00 s)"
_UNIT_ATOM = (r"(?:[kmcuµ]?(?:s|m|N|J|W|Hz|rad|deg)|kg|%|°)"
              r"(?:\^\{?-?\d\}?|\$\^\{?-?\d\}?\$|²|³)?")
_UNIT = rf"(?:1\s*/\s*)?{_UNIT_ATOM}(?:(?:\s*[/*·]\s*|\s+){_UNIT_ATOM})*"
ROUND_UNIT = re.compile(rf"(?:^|\s)\(\s*(?:{_UNIT}|-)\s*\)")
# label-like keywords (of any call) and the methods whose first argument is a label
LABEL_KEYWORDS = {"xlabel", "ylabel", "zlabel", "unit", "quantity"}
LABEL_METHODS = {"set_xlabel", "set_ylabel", "set_zlabel", "supxlabel", "supylabel",
                 "set_label", "_decorate"}


def _texts(node):
    """The string constants an expression can evaluate to; f-string fields read as '{}'."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr):
        return ["".join(v.value if isinstance(v, ast.Constant) else "{}" for v in node.values)]
    return [text for child in ast.iter_child_nodes(node) for text in _texts(child)]


def _label_arguments(tree):
    """(line, text) of every string that ends up in an axis or colour-bar label."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            method = getattr(node.func, "attr", getattr(node.func, "id", ""))
            args = list(node.args[1:3] if method == "_decorate" else node.args[:1])
            if method not in LABEL_METHODS:
                args = []
            args += [k.value for k in node.keywords if k.arg in LABEL_KEYWORDS
                     or (k.arg == "label" and method == "colorbar")]
            for arg in args:
                yield from ((arg.lineno, text) for text in _texts(arg))
        elif isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names = [getattr(t, "id", "") for t in targets]  # e.g. _TIME_LABEL = "time [s]"
            if any(name.lower().endswith("label") for name in names):
                yield from ((node.lineno, text) for text in _texts(node.value))


def _round_bracket_units(paths):
    offenders = []
    for path in paths:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for line, text in _label_arguments(tree):
            if ROUND_UNIT.search(text):
                offenders.append(f"{path.relative_to(ROOT)}:{line}: {text!r}")
    return sorted(set(offenders))


@pytest.mark.parametrize("text", ["time (s)", "(rad)", "torque (N m)", "joint {} (N m)",
                                  "speed (rad/s)", "r - prediction (mN m)", "(mm)",
                                  r"area (m$^2$)", "rate (1/s)", "acceleration (m/s^2)"])
def test_the_label_scan_finds_units_in_round_brackets(text):
    assert ROUND_UNIT.search(text)


@pytest.mark.parametrize("text", ["time [s]", r"$\varphi(t)$ [deg]", "settling time(s) [s]",
                                  "start (t = 0.00 s)", "gravity part $g(q)$", "|e| [m]",
                                  "error (log scale) [m]", "joint angle [deg]"])
def test_the_label_scan_leaves_other_brackets_alone(text):
    assert not ROUND_UNIT.search(text)


def test_the_label_scan_reads_calls_keywords_f_strings_and_label_constants():
    source = "\n".join(['ax.set_ylabel(f"joint {i} (N m)")', 'ax.set(xlabel="time (s)")',
                        'fig.colorbar(m, label="m (m)")', '_X_LABEL = "x (m)"',
                        'plot_errors(ax, t, e, unit="m")',
                        'ax.plot(t, y, label="eq. (15) (rad)")'])
    found = [line for line, text in _label_arguments(ast.parse(source))
             if ROUND_UNIT.search(text)]
    assert sorted(found) == [1, 2, 3, 4]  # a legend entry (label= of plot) is not an axis label


def test_axis_labels_read_quantity_then_unit_in_square_brackets():
    """No axis or colour-bar label anywhere writes its unit as "(s)": it is "quantity [unit]"."""
    paths = sorted((ROOT / "src" / "planar3dof").rglob("*.py"))
    paths += sorted((ROOT / "solutions").glob("*.py"))
    offenders = _round_bracket_units(paths)
    assert not offenders, "units in round brackets (write 'quantity [unit]'):\n" + "\n".join(
        offenders)


# ---------------------------------------------------------------------------- figures


def test_task_figure_title_layout_and_shared_x():
    fig, axs = task_figure(2, "Free motion from q_i", nrows=2)
    assert fig._suptitle.get_text() == "Task 2 \u2013 Free motion from q_i"
    assert fig.get_layout_engine().__class__.__name__ == "ConstrainedLayoutEngine"
    assert axs.shape == (2,)
    t, q = motion()
    plot_joint_angles(axs[0], t, q)
    plot_torques(axs[1], t, q)
    assert axs[0].get_xlabel() == "" and axs[1].get_xlabel() == "time [s]"  # once per column
    assert axs[0].get_shared_x_axes().joined(axs[0], axs[1])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. "Glyph 8211 missing from font": dash must render
        fig.canvas.draw()
    fig, ax = task_figure("11b", "Inverse kinematics", sharex=False)
    assert fig._suptitle.get_text().startswith("Task 11b \u2013")
    assert not isinstance(ax, np.ndarray)


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [((0, "x"), {}, "task"), ((True, "x"), {}, "task"), (("", "x"), {}, "task"),
     ((1, 2), {}, "title"), ((1, "x", 0), {}, "nrows"), ((1, "x", 1, 1.5), {}, "ncols"),
     ((1, "x"), {"figsize": (4, -1)}, "figsize"), ((1, "x"), {"figsize": "big"}, "figsize")],
)
def test_task_figure_rejects_bad_input(args, kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        task_figure(*args, **kwargs)


def test_every_text_of_a_task_figure_is_at_least_9_points():
    arm = Arm()
    t, q = motion()
    fig, axs = task_figure(13, "Cartesian control", 2, 2, sharex=False)
    plot_stroboscopic(axs[0, 0], arm, q, target=[0.9, 0.2, 0.6])
    plot_tcp_position(axs[0, 1], t, arm.forward_kinematics(q), orientation=True)
    plot_joint_angles(axs[1, 0], t, q)
    plot_energy(axs[1, 1], t, np.ones(len(t)), np.zeros(len(t)))
    fig.canvas.draw()
    texts = [x for x in fig.findobj(Text) if x.get_visible() and x.get_text()]
    assert len(texts) > 40
    assert min(x.get_fontsize() for x in texts) >= 9


def test_save_figure_writes_a_small_png_and_closes_the_figure(tmp_path):
    fig, axs = task_figure(7, "Joint PD", nrows=2)
    t, q = motion(2001)
    plot_joint_angles(axs[0], t, q)
    plot_torques(axs[1], t, np.sin(50 * q))  # busy curves
    number = fig.number
    path = save_figure(fig, tmp_path / "new" / "dir", "task07.png")
    assert path == tmp_path / "new" / "dir" / "task07.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size < 300_000
    with Image.open(path) as image:
        assert image.format == "PNG"
        width, height = fig.get_size_inches()
        assert image.size == (round(width * 120), round(height * 120))
    assert not plt.fignum_exists(number)


def _busy_figure():
    fig, axs = task_figure(14, "Layout once", nrows=2, ncols=2, sharex=False)
    t, q = motion(801)
    plot_joint_angles(axs[0, 0], t, q)
    plot_torques(axs[1, 1], t, np.sin(50 * q))
    axs[0, 1].set_title(r"a long title with $\Lambda(q)$ and $\zeta$ to lay out")
    return fig


def test_save_figure_lays_out_once_and_writes_the_same_file_as_savefig(tmp_path):
    """save_figure runs the layout engine itself and draws once; the PNG is the one that
    matplotlib's own savefig (layout pass plus draw) writes, byte for byte."""
    plain = tmp_path / "plain.png"
    fig = _busy_figure()
    fig.savefig(plain, dpi=120, format="png")
    plt.close(fig)
    fig = _busy_figure()
    engine = fig.get_layout_engine()
    draws = []
    fig.canvas.mpl_connect("draw_event", lambda event: draws.append(event))
    saved = save_figure(fig, tmp_path, "laid_out.png")
    assert saved.read_bytes() == plain.read_bytes()
    assert len(draws) == 1
    assert fig.get_layout_engine() is engine and fig.get_dpi() == 100.0


def test_save_figure_gives_the_figure_its_layout_back_when_the_write_fails(tmp_path,
                                                                            monkeypatch):
    import planar3dof.plotting.figures as figures

    def full_disk(figure, path, **options):
        assert figure.get_layout_engine() is None and figure.get_dpi() == 120.0
        raise OSError("No space left on device")

    monkeypatch.setattr(figures, "atomic_savefig", full_disk)
    fig = _busy_figure()
    engine = fig.get_layout_engine()
    with pytest.raises(OSError, match="No space"):
        save_figure(fig, tmp_path, "x.png")
    assert fig.get_layout_engine() is engine and fig.get_dpi() == 100.0
    assert plt.fignum_exists(fig.number)
    plt.close(fig)


@pytest.mark.parametrize("name", ["task07.pdf", "task07", ".png", "sub/task07.png", 7])
def test_save_figure_refuses_bad_names(tmp_path, name):
    fig, _ = task_figure(7, "x")
    with pytest.raises(ValueError, match="^name"):
        save_figure(fig, tmp_path, name)
    assert list(tmp_path.iterdir()) == []


def test_save_figure_rejects_a_non_figure(tmp_path):
    with pytest.raises(ValueError, match="^fig must be a matplotlib Figure"):
        save_figure(axes(), tmp_path, "a.png")


# ---------------------------------------------------------------------------- intervals, zoom


def test_mark_intervals_shades_each_interval_on_every_axes_and_labels_it():
    from planar3dof.plotting import mark_intervals

    fig, axs = task_figure(19, "pushes", nrows=2)
    spans = np.array([[0.3, 1.1], [1.7, 2.05], [2.4, 3.9]])
    shaded = mark_intervals(axs, spans, labels=["a", "b", "c"])
    assert len(shaded) == 6
    for patch, ax, (a, b) in zip(shaded, np.repeat(axs, 3), np.vstack([spans, spans])):
        # the corners in data units, whatever kind of patch axvspan makes
        corners = patch.get_transform().transform(patch.get_path().vertices)
        x = ax.transData.inverted().transform(corners)[:, 0]
        assert x.min() == pytest.approx(a) and x.max() == pytest.approx(b)
    for ax in axs:
        texts = {text.get_text(): text.get_position()[0] for text in ax.texts}
        assert texts == pytest.approx({"a": 0.7, "b": 1.875, "c": 3.15})
    assert not axs[0].get_legend_handles_labels()[0]  # no legend entries


@pytest.mark.parametrize(
    ("intervals", "kwargs", "name"),
    [([[1.0, 0.5]], {}, "intervals"), ([1.0, 2.0, 3.0], {}, "intervals"),
     ([[0.0, 1.0]], {"labels": ["a", "b"]}, "labels"), ([[0.0, 1.0]], {"alpha": 2}, "alpha")],
)
def test_mark_intervals_rejects_bad_input(intervals, kwargs, name):
    from planar3dof.plotting import mark_intervals

    with pytest.raises(ValueError, match=rf"^{name}\b"):
        mark_intervals(axes(), intervals, **kwargs)


def test_zoom_inset_copies_the_chosen_lines_and_fits_them():
    from planar3dof.plotting import zoom_inset

    ax = axes()
    t = np.linspace(0.0, 2.0, 201)
    small = -10.0 * (1.0 - np.exp(-3.0 * t))
    (line,) = ax.plot(t, small, color="#CC79A7", lw=2.0, ls="-.")
    far = ax.axhline(350.0, color="k", ls="--")  # left out of the zoom
    level = ax.axhline(-10.0, color="0.3", lw=1.2, ls=":")
    inset = zoom_inset(ax, [line, level], title="zoom [deg]")
    assert inset in ax.child_axes and inset.get_title() == "zoom [deg]"
    copy, flat = inset.get_lines()
    np.testing.assert_array_equal(copy.get_xydata(), line.get_xydata())
    assert (copy.get_color(), copy.get_linewidth(), copy.get_linestyle()) == \
        ("#CC79A7", 2.0, "-.")
    assert flat.get_ydata()[0] == -10.0 and flat.get_linestyle() == ":"
    assert tuple(flat.get_xdata()) == (0.0, 1.0)  # still across the whole inset
    low, high = inset.get_ylim()
    assert low < -10.0 and 0.0 < high < 5.0  # fits the copied lines, not the 350 of `far`
    assert far.get_ydata()[0] > high
    limited = zoom_inset(ax, [line], (0.1, 0.1, 0.3, 0.3), xlim=(0.5, 1.0), ylim=(-9.0, -7.0))
    assert limited.get_xlim() == (0.5, 1.0) and limited.get_ylim() == (-9.0, -7.0)


def test_zoom_inset_rejects_lines_of_another_axes_and_bad_bounds():
    from planar3dof.plotting import zoom_inset

    ax, other = axes(), axes()
    (mine,) = ax.plot([0, 1], [0, 1])
    (theirs,) = other.plot([0, 1], [1, 0])
    with pytest.raises(ValueError, match="^lines"):
        zoom_inset(ax, [theirs])
    with pytest.raises(ValueError, match="^lines"):
        zoom_inset(ax, [])
    with pytest.raises(ValueError, match="^bounds"):
        zoom_inset(ax, [mine], (0.1, 0.1, 0.0, 0.3))


# ---------------------------------------------------------------------------- compliance, pushes


def test_compliance_ellipse_holds_the_deflections_of_all_forces_of_one_size():
    from planar3dof.plotting import plot_compliance_ellipse

    rng = np.random.default_rng(19)
    A = rng.normal(size=(2, 2))
    K = A @ A.T + np.diag([300.0, 80.0])  # a full, anisotropic stiffness in N/m
    C = np.linalg.inv(K)
    pose, f = np.array([0.83, -0.41, 2.2]), 7.5
    ax = axes()
    ellipse = plot_compliance_ellipse(ax, pose, C, f, axis_labels=("x", "y"), label="all",
                                      center_label="held")
    d = ellipse.get_xydata() - pose[:2]
    # back in the turned frame, d = R(phi) C F: F = K R^T d must have the size f everywhere
    R = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
    np.testing.assert_allclose(np.linalg.norm(d @ R @ K.T, axis=1), f, rtol=1e-12)
    # the frame's axes through the held point, and the window 1.4 times the largest deflection
    x_axis, y_axis = ax.get_lines()[:2]
    for line, u in zip((x_axis, y_axis), R.T):
        ends = line.get_xydata() - pose[:2]
        assert abs(ends[1] @ np.array([-u[1], u[0]])) < 1e-12 and ends[1] @ u > 0
    span = 0.5 * np.ptp(ax.get_xlim())
    assert span == pytest.approx(1.4 * np.linalg.norm(d, axis=1).max(), rel=1e-3)
    assert np.mean(ax.get_ylim()) == pytest.approx(pose[1])
    assert [h.get_label() for h in ax.get_legend_handles_labels()[0]] == ["x", "y", "all", "held"]
    ax = axes()
    plot_compliance_ellipse(ax, pose, C, f, span=0.2)  # no frame axes, no cross
    assert len(ax.get_lines()) == 1 and 0.5 * np.ptp(ax.get_xlim()) == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [(([0.0, 0.0], np.eye(2), 1.0), {}, "pose"), (([0, 0, 0], np.eye(3), 1.0), {}, "compliance"),
     (([0, 0, 0], np.eye(2), -1.0), {}, "force"), (([0, 0, 0], np.eye(2), 1.0), {"span": 0},
                                                   "span"),
     (([0, 0, 0], np.eye(2), 1.0), {"axis_labels": ["x"]}, "axis_labels")],
)
def test_compliance_ellipse_rejects_bad_input(args, kwargs, name):
    from planar3dof.plotting import plot_compliance_ellipse

    with pytest.raises(ValueError, match=rf"^{name}\b"):
        plot_compliance_ellipse(axes(), *args, **kwargs)


def test_push_paths_end_on_the_rest_point_of_each_push_with_its_force_arrow():
    from planar3dof.disturbances import Pulse, Pulses
    from planar3dof.plotting import plot_push_paths

    t = np.linspace(0.0, 3.0, 301)
    x = np.column_stack([np.cos(2.0 * t), np.sin(3.0 * t), t])  # any path; phi is ignored
    forces = [[3.0, 4.0], [-1.0, 0.2]]
    pushes = Pulses(Pulse(0.5, 0.8, forces[0]), Pulse(1.7, 0.65, forces[1]))
    ax = axes()
    ax.set_xlim(-2.0, 2.0)
    dots = plot_push_paths(ax, t, x, pushes, labels=["first", "second"], colors=["r", "b"])
    paths = ax.get_lines()[0::2]
    np.testing.assert_array_equal(paths[0].get_xydata(), x[(t >= 0.5) & (t < 1.7), :2])
    np.testing.assert_array_equal(paths[1].get_xydata(), x[t >= 1.7, :2])
    for dot, stop, force, arrow in zip(dots, (1.3, 2.35), forces, ax.texts):
        k = np.flatnonzero(t < stop)[-1]
        np.testing.assert_array_equal(dot.get_xydata()[0], x[k, :2])
        # the arrow ends on the dot and points along the force, 30 % of the x axis long
        tail = np.asarray(arrow.xyann) if hasattr(arrow, "xyann") else np.asarray(arrow.xytext)
        head = np.asarray(arrow.xy)
        np.testing.assert_allclose(head, x[k, :2])
        np.testing.assert_allclose(head - tail, 1.2 * np.asarray(force) / np.hypot(*force))
    assert [d.get_label() for d in dots] == ["first", "second"]
    assert [d.get_color() for d in dots] == ["r", "b"]


def test_push_paths_reject_bad_input():
    from planar3dof.disturbances import Pulse
    from planar3dof.plotting import plot_push_paths

    t, x = np.linspace(0, 1, 11), np.zeros((11, 2))
    with pytest.raises(ValueError, match="^pushes"):
        plot_push_paths(axes(), t, x, [[1.0, 0.0]])
    with pytest.raises(ValueError, match="^labels"):
        plot_push_paths(axes(), t, x, [Pulse(0.1, 0.2, [1.0, 0.0])], labels=["a", "b"])
    with pytest.raises(ValueError, match="^x"):
        plot_push_paths(axes(), t, x[:5], [Pulse(0.1, 0.2, [1.0, 0.0])])


# -- cases in one axes, event marks, joint-space maps, quaternions ----------------------


def test_plot_cases_draws_one_labelled_line_per_case_with_floor_and_log():
    from planar3dof.plotting import plot_cases

    ax = axes()
    t = np.linspace(0.0, 1.0, 11)
    cases = {"off": np.exp(-t), "on": np.where(t > 0.5, 0.0, 1.0 - t)}
    lines = plot_cases(ax, t, cases, unit="mm", quantity="deviation", log=True, floor=1e-3,
                       colors={"off": "0.4", "on": "#0072B2"}, styles={"on": "--"},
                       ylim=(1e-3, 2.0), title="two runs")
    assert [line.get_label() for line in lines] == ["off", "on"]
    np.testing.assert_allclose(lines[0].get_ydata(), np.exp(-t))
    np.testing.assert_allclose(lines[1].get_ydata(), np.maximum(cases["on"], 1e-3))
    assert lines[1].get_linestyle() == "--" and to_hex(lines[0].get_color()) == "#666666"
    assert ax.get_yscale() == "log" and ax.get_xscale() == "linear"
    assert ax.get_ylabel() == "deviation [mm]" and ax.get_xlabel() == "time [s]"
    assert ax.get_title() == "two runs" and ax.get_ylim() == pytest.approx((1e-3, 2.0))
    assert [text.get_text() for text in ax.get_legend().get_texts()] == ["off", "on"]
    # NaN leaves a gap; inf, a wrong length or a missing colour are refused
    gap = plot_cases(axes(), t, {"a": np.where(t > 0.5, np.nan, t)}, unit="-", quantity="q")
    assert np.isnan(gap[0].get_ydata()[-1])
    for bad, match in (({"a": np.full(11, np.inf)}, "finite"), ({"a": t[:5]}, "samples"),
                       ({}, "non-empty")):
        with pytest.raises(ValueError, match=match):
            plot_cases(axes(), t, bad, unit="-", quantity="q")
    with pytest.raises(ValueError, match="^colors has no entry"):
        plot_cases(axes(), t, cases, unit="-", quantity="q", colors={"off": "k"})
    with pytest.raises(ValueError, match="^log"):
        plot_cases(axes(), t, cases, unit="-", quantity="q", log="z")
    with pytest.raises(ValueError, match="^unit"):
        plot_cases(axes(), t, cases, unit="", quantity="q")


def test_mark_times_draws_vertical_lines_on_every_axes():
    from planar3dof.plotting import mark_times

    fig, grid = task_figure(17, "x", nrows=2, ncols=2)
    lines = mark_times(grid[:, 0], [0.2, 1.4, 1.9])
    assert len(lines) == 6
    for ax in grid[:, 0]:
        xs = sorted(line.get_xdata()[0] for line in ax.get_lines())
        assert xs == pytest.approx([0.2, 1.4, 1.9])
    assert not grid[0, 1].get_lines()
    assert len(mark_times(grid[0, 1], 0.5)) == 1
    with pytest.raises(ValueError, match="Axes"):
        mark_times([], [1.0])
    with pytest.raises(ValueError, match="^times"):
        mark_times(grid[0, 0], ["a"])


def test_plot_joint_map_in_degrees_with_levels():
    from planar3dof.plotting import plot_joint_map

    ax = axes()
    angles = np.linspace(-np.pi, np.pi, 13)
    q2, q3 = np.meshgrid(angles, angles, indexing="ij")
    values = np.abs(np.sin(q2)) + 0.1 * np.cos(q3)
    levels = np.linspace(-0.1, 1.1, 7)
    filled = plot_joint_map(ax, q2, q3, values, levels=levels, title="map")
    np.testing.assert_allclose(filled.levels, levels)
    assert ax.get_xlim() == pytest.approx((-180.0, 180.0))
    assert ax.get_xlabel() == "$q_2$ [deg]" and ax.get_ylabel() == "$q_3$ [deg]"
    ticks = [x for x in ax.get_xticks() if -180.0 <= x <= 180.0]  # those in view
    assert ticks == pytest.approx([-180.0, -90.0, 0.0, 90.0, 180.0])
    with pytest.raises(ValueError, match="same shape"):
        plot_joint_map(axes(), q2, q3, values[:, :5], levels=levels)
    with pytest.raises(ValueError, match="^levels"):
        plot_joint_map(axes(), q2, q3, values, levels=[1.0, 0.5])


def test_plot_quaternion_components_and_labels():
    from planar3dof.plotting import plot_quaternion

    ax = axes()
    t = np.linspace(0.0, 1.0, 21)
    theta = 3.0 * t
    q = np.column_stack([np.cos(theta / 2), 0 * t, 0 * t, np.sin(theta / 2)])
    lines = plot_quaternion(ax, t, q)
    assert [line.get_label() for line in lines] == [r"$\eta$", r"$\epsilon_1$",
                                                    r"$\epsilon_2$", r"$\epsilon_3$"]
    np.testing.assert_allclose(lines[3].get_ydata(), np.sin(theta / 2))
    assert lines[1].get_linestyle() != lines[2].get_linestyle()  # apart where they overlap
    assert to_hex(lines[3].get_color()) == to_hex(CARTESIAN_COLORS[2])
    two = plot_quaternion(axes(), t, q, components=(0, 3))
    assert [line.get_label() for line in two] == [r"$\eta$", r"$\epsilon_3$"]
    with pytest.raises(ValueError, match="^components"):
        plot_quaternion(axes(), t, q, components=(0, 4))
    with pytest.raises(ValueError, match="^q must have shape"):
        plot_quaternion(axes(), t, q[:, :3])


# -- numbers for titles, the workspace, configurations, a TCP trace, sweeps, the IK loop --


def test_format_numbers_scales_formats_and_replaces_non_finite_values():
    from planar3dof.plotting import format_numbers

    values = [0.5412, 0.0551, 0.0]
    assert format_numbers(values, ".1f", scale=100, unit="%") == "54.1 %, 5.5 %, 0.0 %"
    assert format_numbers(2.5e-4, ".2f", scale=1e3) == "0.25"
    assert format_numbers([1.234, math.inf], ".2f", unit="s", inf="> 3 s") == "1.23 s, > 3 s"
    assert format_numbers([math.nan]) == "nan"
    assert format_numbers(np.array([1.0, 22.0, 333.0])) == ", ".join(
        f"{v:.3g}" for v in (1.0, 22.0, 333.0))
    for args, kwargs, match in ((([1.0],), {"fmt": "q"}, "^fmt"), ((["a"],), {}, "^values"),
                                (([[1.0]],), {}, "^values"), (([1.0],), {"unit": 3}, "^unit")):
        with pytest.raises(ValueError, match=match):
            format_numbers(*args, **kwargs)


def test_workspace_boundary_is_the_circle_of_the_reach():
    from planar3dof.plotting import plot_workspace_boundary

    arm = random_arm(1303)
    ax = axes()
    line = plot_workspace_boundary(ax, arm, scale=1e3)
    radius = np.hypot(line.get_xdata(), line.get_ydata())
    np.testing.assert_allclose(radius, 1e3 * sum(arm.params.l), rtol=1e-12)
    assert line.get_label() == "workspace boundary" and line.get_linestyle() == "--"
    with pytest.raises(ValueError, match="^scale"):
        plot_workspace_boundary(axes(), arm, scale=0.0)
    with pytest.raises(ValueError, match="^arm"):
        plot_workspace_boundary(axes(), "arm")


def test_plot_targets_marks_and_numbers_each_target():
    from planar3dof.plotting import TARGET_COLOR, plot_targets

    ax = axes()
    targets = np.array([[0.9, -0.6, 0.3], [1.0, 0.4, 0.1], [0.3, 1.0, -2.0]])
    markers = plot_targets(ax, targets, label="targets 1-3", scale=1e3)
    np.testing.assert_allclose(markers.get_xdata(), 1e3 * targets[:, 0])
    np.testing.assert_allclose(markers.get_ydata(), 1e3 * targets[:, 1])
    assert markers.get_marker() == "X"
    assert to_hex(markers.get_markerfacecolor()) == to_hex(TARGET_COLOR)
    assert [text.get_text() for text in ax.texts] == ["1", "2", "3"]
    np.testing.assert_allclose([text.xy for text in ax.texts], 1e3 * targets[:, :2])
    lone = axes()
    plot_targets(lone, [0.2, 0.1], numbered=False)
    assert not lone.texts and len(lone.get_lines()) == 1
    with pytest.raises(ValueError, match="^targets"):
        plot_targets(axes(), [[0.1, 0.2, 0.3, 0.4]])
    with pytest.raises(ValueError, match="^targets"):
        plot_targets(axes(), [[0.1, np.nan]])


def test_plot_tcp_trace_colours_by_time_and_holds_path_and_target_in_a_square_window():
    from planar3dof.plotting import plot_tcp_trace

    rng = np.random.default_rng(1304)
    fig, ax = task_figure(13, "trace")
    t = np.linspace(4.3, 6.3, 201)
    target = np.array([0.0, 1.5])
    x = target + np.column_stack([0.008 * np.sin(3 * t), -0.02 + 0.019 * np.cos(2 * t)])
    x = np.column_stack([x, rng.normal(size=len(t))])  # an orientation column, ignored
    arm = random_arm(1305)
    dots = plot_tcp_trace(ax, t, x, target=target, arm=arm, title="zoom")
    np.testing.assert_allclose(dots.get_offsets(), 1e3 * x[:, :2])
    np.testing.assert_allclose(dots.get_array(), t)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x1 - x0 == pytest.approx(y1 - y0)  # square, so equal aspect fills the box
    points = np.vstack([1e3 * x[:, :2], 1e3 * target])
    assert (points[:, 0] > x0).all() and (points[:, 0] < x1).all()
    assert (points[:, 1] > y0).all() and (points[:, 1] < y1).all()
    assert ax.get_xlabel() == "x [mm]" and ax.get_ylabel() == "y [mm]"
    assert ax.get_title() == "zoom"
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel() == "time [s]"  # the colour bar
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels == ["TCP (colour: time)", "workspace boundary", "target"]
    with pytest.raises(ValueError, match="^x has"):
        plot_tcp_trace(axes(), t, x[:-1])
    with pytest.raises(ValueError, match="^unit"):
        plot_tcp_trace(axes(), t, x, unit="")


def test_plot_configurations_draws_each_arm_by_its_own_kinematics():
    from planar3dof.plotting import ARM_COLOR, plot_configurations

    arm = random_arm(1306)
    l = np.asarray(arm.params.l)
    rng = np.random.default_rng(1306)
    q = rng.uniform(-np.pi, np.pi, (4, 3))
    ax = axes()
    drawn = plot_configurations(ax, arm, q, labels=["start", "ends", None, "last"],
                                colors=[None, None, None, "#D55E00"], targets=[[0.4, 0.2]],
                                boundary=True, title="holds")
    assert len(drawn) == 4
    for artists, qk in zip(drawn, q):
        angles = np.cumsum(qk)  # absolute link angles, summed by hand
        joints = np.vstack([[0.0, 0.0], np.cumsum(l[:, None] * np.column_stack(
            [np.cos(angles), np.sin(angles)]), axis=0)])
        np.testing.assert_allclose(np.column_stack(artists.links.get_data()), joints,
                                   atol=1e-12)
        assert artists.frame is None
    np.testing.assert_allclose([a.links.get_alpha() for a in drawn], [0.3, 0.5, 0.7, 0.9])
    assert to_hex(drawn[0].links.get_color()) == to_hex(ARM_COLOR)
    assert to_hex(drawn[-1].links.get_color()) == "#d55e00"
    legend = [text.get_text() for text in ax.get_legend().get_texts()]
    assert legend == ["workspace boundary", "start", "ends", "last", "targets"]
    assert [text.get_text() for text in ax.texts if text.get_text() == "1"] == ["1"]
    assert ax.get_title() == "holds"
    with pytest.raises(ValueError, match="^labels must have 4"):
        plot_configurations(axes(), arm, q, labels=["a"])
    with pytest.raises(ValueError, match="^alphas"):
        plot_configurations(axes(), arm, q, alphas=[0.2, 0.4, 0.6, 1.5])
    with pytest.raises(ValueError, match="^q must"):
        plot_configurations(axes(), arm, q[:, :2])


def test_plot_sweep_draws_converged_runs_failures_at_the_cap_and_labelled_marks():
    from planar3dof.plotting import plot_sweep

    ax = axes()
    gains = np.array([0.2, 0.25, 0.3, 0.35, 0.5])
    counts = np.array([1300, 1050, 870, 740, 3000])
    ok = np.array([True, True, True, True, False])
    lines = plot_sweep(ax, gains, counts, ok, cap=3000, xlabel="gain K [-]",
                       ylabel="iterations [-]", marks={"bound": 0.463, "safe": 0.154},
                       failed_label="not converged")
    np.testing.assert_allclose(lines[0].get_xdata(), gains[ok])
    np.testing.assert_allclose(lines[0].get_ydata(), counts[ok])
    np.testing.assert_allclose(lines[1].get_xdata(), [0.5])
    np.testing.assert_allclose(lines[1].get_ydata(), [3000])
    assert [line.get_xdata()[0] for line in lines[2:]] == [0.463, 0.154]
    assert len({line.get_linestyle() for line in lines[2:]}) == 2
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels == ["converged", "not converged", "bound (0.463)", "safe (0.154)"]
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "gain K [-]"
    with pytest.raises(ValueError, match="^ok must"):
        plot_sweep(axes(), gains, counts, ok[:3], cap=1.0, xlabel="K", ylabel="n")
    with pytest.raises(ValueError, match="^counts has"):
        plot_sweep(axes(), gains, counts[:3], ok, cap=1.0, xlabel="K", ylabel="n")
    with pytest.raises(ValueError, match="^marks"):
        plot_sweep(axes(), gains, counts, ok, cap=1.0, xlabel="K", ylabel="n",
                   marks={str(k): 0.1 * k for k in range(6)})


def test_draw_ik_loop_shows_the_step_block_in_a_closed_loop():
    from planar3dof.plotting import draw_ik_loop

    ax = axes()
    draw_ik_loop(ax, r"$J^{-1}(q_k)$", title="Newton")
    texts = [text.get_text() for text in ax.texts]
    for block in (r"$J^{-1}(q_k)$", r"$K$", r"$z^{-1}$", r"$f(q)$", r"$x_d$", r"$f(q_k)$"):
        assert block in texts
    assert texts.count(r"$\Sigma$") == 2 and "\N{MINUS SIGN}" in texts  # e = x_d - f(q)
    assert ax.get_title() == "Newton" and not ax.axison
    with pytest.raises(ValueError, match="^step_block"):
        draw_ik_loop(axes(), "")
    with pytest.raises(ValueError, match="^ax"):
        draw_ik_loop("ax", "J")


def test_plot_residuals_draws_each_joint_with_its_torque_thresholds_detection_and_contact():
    from matplotlib.patches import Polygon, Rectangle

    from planar3dof.plotting import plot_residuals

    rng = np.random.default_rng(21)
    t = np.linspace(0.0, 1.0, 101)
    r, true = rng.normal(size=(101, 3)), rng.normal(size=(101, 3))
    threshold = [0.7, 1.9, 0.25]
    ax = axes()
    handles = plot_residuals(ax, t, r, true=true, threshold=threshold, detection=0.43,
                             contact=(0.4, 0.6), title="a contact")
    assert [h.get_label() for h in handles] == ["$r_1$", "$r_2$", "$r_3$", r"true $\tau_{ext}$",
                                                r"$\pm$ threshold", "detection"]
    for i, line in enumerate(handles[:3]):
        np.testing.assert_array_equal(line.get_ydata(), r[:, i])
        assert to_hex(line.get_color()) == to_hex(JOINT_COLORS[i])
    dashed = [line for line in ax.lines if line.get_linestyle() == "--"]
    assert len(dashed) == 3  # one true external torque per joint (not an empty loop)
    for i, line in enumerate(dashed):
        np.testing.assert_array_equal(line.get_ydata(), true[:, i])
    levels = sorted(line.get_ydata()[0] for line in ax.lines if line.get_linestyle() == ":")
    np.testing.assert_allclose(levels, sorted([-x for x in threshold] + threshold))
    assert [line.get_xdata()[0] for line in ax.lines if line.get_linestyle() == "-."] == [0.43]
    spans = [p for p in ax.patches if isinstance(p, (Polygon, Rectangle))]
    assert len(spans) == 1
    x = spans[0].get_xy()[:, 0] if isinstance(spans[0], Polygon) else [spans[0].get_x()]
    assert min(x) == pytest.approx(0.4)
    assert ax.get_ylabel() == "residual $r$ [N m]" and ax.get_xlabel() == "time [s]"
    assert ax.get_title() == "a contact" and ax.get_legend() is not None
    # one joint alone, without a legend; its handles are those of the residual only
    ax = axes()
    only = plot_residuals(ax, t, r, joints=[1], quantity="joint 2 torque", legend=None)
    assert len(only) == 1 and len(ax.lines) == 1 and ax.get_legend() is None
    np.testing.assert_array_equal(only[0].get_ydata(), r[:, 1])
    assert ax.get_ylabel() == "joint 2 torque [N m]"


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"joints": [3]}, "joints"), ({"joints": [0, 0]}, "joints"), ({"joints": []}, "joints"),
    ({"threshold": [1.0, 0.0, 1.0]}, "threshold"), ({"detection": np.nan}, "detection"),
    ({"contact": (0.5, 0.2)}, "contact"), ({"true": np.zeros((5, 3))}, "true"),
    ({"width": 0.0}, "width"),
])
def test_plot_residuals_rejects_bad_input(kwargs, name):
    from planar3dof.plotting import plot_residuals

    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match=f"^{name}"):
        plot_residuals(axes(), t, np.zeros((11, 3)), **kwargs)
    with pytest.raises(ValueError, match="^r"):
        plot_residuals(axes(), t, np.zeros((10, 3)))


def test_plot_error_histories_draws_each_runs_error_norm_and_marks_a_run_that_stopped_at_once():
    from planar3dof import ik
    from planar3dof.plotting import plot_error_histories

    rng = np.random.default_rng(11)
    arm = random_arm(rng)
    q_star = np.array([0.4, -1.1, 0.7]) + rng.uniform(-0.2, 0.2, 3)
    x_d = arm.forward_kinematics(q_star)
    runs = {"Newton": ik.newton(arm, x_d, q_star + 0.3),
            "gradient": ik.gradient(arm, x_d, q_star + 0.3, max_iter=20_000),
            "Newton, singular": ik.newton(arm, x_d, [0.3, 0.0, 0.5])}  # q2 = 0: det J = 0
    assert runs["Newton, singular"].iterations == 0 and not runs["Newton, singular"].success
    assert runs["Newton"].success and runs["gradient"].success
    ax = axes()
    lines = plot_error_histories(ax, runs, colors=["#0072B2", "#D55E00", "#0072B2"],
                                 styles={"Newton": {"marker": "o"}, "gradient": "--"}, tol=1e-10,
                                 title="three runs")
    length = max(len(r.errors) for r in runs.values())
    for line, r in zip(lines, runs.values()):
        norms = np.sqrt((r.errors**2).sum(axis=1))  # the plain norm: weights are ones
        y = np.asarray(line.get_ydata(), dtype=float)
        assert len(y) == length and np.isnan(y[len(norms):]).all()
        np.testing.assert_allclose(y[:len(norms)], norms, rtol=1e-12)
        np.testing.assert_array_equal(line.get_xdata(), np.arange(length))
    assert [line.get_label() for line in lines] == [
        "Newton", "gradient", "Newton, singular: stopped, singular Jacobian"]
    assert lines[0].get_marker() == "o" and lines[1].get_linestyle() == "--"
    assert lines[2].get_marker() == "X" and to_hex(lines[1].get_color()) == "#d55e00"
    tol = [line for line in ax.lines if line.get_label() == "tolerance 1e-10"]
    assert len(tol) == 1 and tol[0].get_ydata()[0] == 1e-10
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "iteration k [-]"
    assert ax.get_ylabel() == "$|e_k|$ [m, rad]" and ax.get_title() == "three runs"
    assert [t.get_text() for t in ax.get_legend().get_texts()][-1] == "tolerance 1e-10"
    # anything with error_norms will do; colours by name follow the appended label
    class Run:
        error_norms = np.array([1.0, 0.1, 0.01])

    drawn = plot_error_histories(axes(), {"a": Run()}, colors={"a": "k"}, legend=None,
                                 quantity="residual", unit="N")
    assert drawn[0].axes.get_legend() is None and drawn[0].axes.get_ylabel() == "residual [N]"
    for bad, kwargs, name in (({}, {}, "results"), ({"a": object()}, {}, r"results\['a'\]"),
                              ({"a": Run()}, {"styles": "--"}, "styles"),
                              ({"a": Run()}, {"tol": -1.0}, "tol")):
        with pytest.raises(ValueError, match=f"^{name}"):
            plot_error_histories(axes(), bad, **kwargs)


def test_plot_columns_draws_column_k_of_every_case_and_the_target_in_panel_k():
    from planar3dof.plotting import plot_columns

    rng = np.random.default_rng(12)
    t = np.linspace(0.0, 2.0, 41)
    cases = {f"case {i}": rng.normal(size=(41, 3)) for i in range(2)}
    target = np.array([0.3, -1.2, 2.5])
    fig, panels = task_figure(1, "columns", nrows=3)
    lines = plot_columns(panels, t, cases, target=target, quantities=["a", "b", "c"],
                         unit=["m", "m", "deg"], colors=["#0072B2", "#D55E00"],
                         titles=["one", "two", "three"])
    assert len(lines) == 3
    for k, (ax, drawn) in enumerate(zip(panels, lines)):
        assert [line.get_label() for line in drawn] == ["case 0", "case 1", "desired"]
        for line, values in zip(drawn, cases.values()):
            np.testing.assert_array_equal(line.get_ydata(), values[:, k])
        np.testing.assert_array_equal(drawn[2].get_ydata(), np.full(41, target[k]))
        assert drawn[2].get_linestyle() == "--" and to_hex(drawn[2].get_color()) == to_hex("0.3")
        assert to_hex(drawn[1].get_color()) == "#d55e00"
        assert ax.get_ylabel() == ["a [m]", "b [m]", "c [deg]"][k]
        assert ax.get_title() == ["one", "two", "three"][k]
    # without a target, one unit for all panels, no legend
    fig, panels = task_figure(1, "columns", nrows=2)
    two = {"x": np.ones((41, 2))}
    drawn = plot_columns(panels, t, two, quantities=["p", "q"], unit="N", legend=None)
    assert [len(d) for d in drawn] == [1, 1] and panels[1].get_ylabel() == "q [N]"
    assert panels[0].get_legend() is None
    for kwargs, name in (({"cases": {"x": np.ones((41, 3))}}, r"cases\['x'\]"),
                         ({"quantities": ["p"]}, "quantities"), ({"unit": ["N"]}, "unit"),
                         ({"colors": ["k", "r"]}, "colors"), ({"target": [1.0, 2.0, 3.0]},
                                                               "target"),
                         ({"cases": {}}, "cases"), ({"titles": "one"}, "titles")):
        arguments = {"cases": two, "quantities": ["p", "q"], "unit": "N"} | kwargs
        with pytest.raises(ValueError, match=f"^{name}"):
            plot_columns(panels, t, arguments.pop("cases"), **arguments)


def test_plot_joint_map_draws_a_level_line_and_joint_paths_with_their_start():
    from planar3dof.plotting import plot_joint_map

    ax = axes()
    angles = np.linspace(-np.pi, np.pi, 25)
    q2, q3 = np.meshgrid(angles, angles, indexing="ij")
    values = np.hypot(q2, q3)  # distance from the origin: its level 1 is the unit circle
    s = np.linspace(0.0, 1.0, 7)
    path = np.column_stack([0.3 + s, 0.5 * s, -s])  # all three joints; q2, q3 are drawn
    plot_joint_map(ax, q2, q3, values, levels=np.linspace(0.0, 5.0, 6), level=1.0,
                   level_label="r = 1", paths={"run": path, "other": path[::-1]},
                   path_colors=["#D55E00", "k"])
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["run"].get_xdata(), np.rad2deg(path[:, 1]))
    np.testing.assert_allclose(lines["run"].get_ydata(), np.rad2deg(path[:, 2]))
    assert to_hex(lines["other"].get_color()) == "#000000"
    starts = [line for line in ax.get_lines() if line.get_marker() == "o"]
    np.testing.assert_allclose([[line.get_xdata()[0], line.get_ydata()[0]] for line in starts],
                               np.rad2deg([path[0, 1:], path[-1, 1:]]))
    # the level line lies on the circle of radius 1 rad = 57.3 deg, in white
    contour = ax.collections[-1]
    assert to_hex(contour.get_edgecolor()[0]) == "#ffffff"
    vertices = np.vstack([p.vertices for p in contour.get_paths() if len(p.vertices)])
    np.testing.assert_allclose(np.hypot(*vertices.T), np.rad2deg(1.0), rtol=0.02)
    assert {t.get_text() for t in ax.get_legend().get_texts()} == {"r = 1", "run", "other"}
    # default path colours differ from each other; bad input is refused by name
    default = axes()
    plot_joint_map(default, q2, q3, values, levels=[0.0, 5.0], paths={"a": path, "b": path})
    assert len({line.get_color() for line in default.get_lines()}) == 2
    for kwargs, name in (({"paths": [path]}, "paths"), ({"paths": {"a": path[:, :2]}},
                                                          r"paths\['a'\]"),
                         ({"paths": {"a": path}, "path_colors": ["k", "r"]}, "path_colors"),
                         ({"level": np.nan}, "level")):
        with pytest.raises(ValueError, match=f"^{name}"):
            plot_joint_map(axes(), q2, q3, values, levels=[0.0, 5.0], **kwargs)


def test_plot_cases_takes_styles_as_a_list_in_the_order_of_the_cases():
    from planar3dof.plotting import plot_cases

    ax = axes()
    t = np.linspace(0.0, 1.0, 11)
    lines = plot_cases(ax, t, {"a": t, "b": 2 * t, "c": 3 * t}, unit="m", quantity="x",
                       styles=[None, "--", {"marker": "o", "lw": 3.0}])
    assert [line.get_linestyle() for line in lines] == ["-", "--", "-"]
    assert lines[2].get_marker() == "o" and lines[2].get_linewidth() == 3.0
    assert lines[0].get_linewidth() == 1.6  # the default width
    with pytest.raises(ValueError, match="^styles must have 3 entries"):
        plot_cases(axes(), t, {"a": t, "b": t, "c": t}, unit="m", quantity="x", styles=["--"])


def test_mark_intervals_centres_its_label_as_seen_on_a_log_axis():
    from planar3dof.plotting import mark_intervals

    linear, log = axes(), axes()
    log.set_xscale("log")
    for ax in (linear, log):
        mark_intervals(ax, [[1e-12, 1e-8]], labels=["span"])
    (x_linear, _), (x_log, _) = (ax.texts[0].get_position() for ax in (linear, log))
    assert x_linear == pytest.approx(0.5 * (1e-12 + 1e-8))
    assert math.log10(x_log) == pytest.approx(-10.0)  # the middle of the decades


def test_plot_cases_levels_are_horizontal_lines_after_the_cases_restyled_by_label():
    from planar3dof.plotting import plot_cases

    ax = axes()
    t = np.linspace(0.0, 2.0, 21)
    cases = {"run": 0.3 + np.sin(t)}
    lines = plot_cases(ax, t, cases, unit="m", quantity="x", levels={"target": 0.75,
                       "_hidden": -0.2, "limit": np.float64(1.1)}, styles={"limit": {
                           "color": "#D55E00", "ls": ":"}, "_hidden": "-"})
    assert [line.get_label() for line in lines] == ["run", "target", "_hidden", "limit"]
    for line, value in zip(lines[1:], (0.75, -0.2, 1.1)):
        # a horizontal line across the axes: constant y, x from 0 to 1 in axes coordinates
        assert list(line.get_ydata()) == [value, value] and list(line.get_xdata()) == [0, 1]
    assert lines[1].get_linestyle() == "--" and to_hex(lines[1].get_color()) == to_hex("0.3")
    assert lines[3].get_linestyle() == ":" and to_hex(lines[3].get_color()) == "#d55e00"
    assert lines[2].get_linestyle() == "-" and lines[1].get_linewidth() == 1.0
    # the legend lists the cases, then the levels without a leading underscore
    assert [text.get_text() for text in ax.get_legend().get_texts()] == ["run", "target", "limit"]
    for bad, match in (({"x": np.inf}, r"^levels\['x'\]"), ([0.5], "^levels must"),
                       ({"x": "high"}, r"^levels\['x'\]")):
        with pytest.raises(ValueError, match=match):
            plot_cases(axes(), t, cases, unit="m", quantity="x", levels=bad)
