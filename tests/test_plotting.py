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


@pytest.mark.parametrize("name", ["task07.pdf", "task07", ".png", "sub/task07.png", 7])
def test_save_figure_refuses_bad_names(tmp_path, name):
    fig, _ = task_figure(7, "x")
    with pytest.raises(ValueError, match="^name"):
        save_figure(fig, tmp_path, name)
    assert list(tmp_path.iterdir()) == []


def test_save_figure_rejects_a_non_figure(tmp_path):
    with pytest.raises(ValueError, match="^fig must be a matplotlib Figure"):
        save_figure(axes(), tmp_path, "a.png")
