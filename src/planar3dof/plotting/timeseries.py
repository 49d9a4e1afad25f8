"""Signals over time: joint angles, velocities, torques, TCP pose, errors, energy."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from ..validation import (
    check_flag,
    constant_or_series,
    finite_number,
    per_joint,
    positive,
    series,
    strings,
    time_samples,
    unit_interval,
    vector,
)
from .style import (
    _TIME_LABEL,
    CARTESIAN_COLORS,
    ENERGY_COLORS,
    JOINT_COLORS,
    _check_axes,
    _decorate,
    _indexed,
    _indexed_xy,
    _legend,
)

__all__ = [
    "plot_joint_angles",
    "plot_joint_velocities",
    "plot_torques",
    "plot_tcp_position",
    "plot_tcp_orientation",
    "plot_errors",
    "plot_energy",
    "plot_cases",
    "plot_error_histories",
    "plot_columns",
    "mark_times",
    "plot_quaternion",
    "mark_intervals",
    "zoom_inset",
    "plot_sweep",
    "plot_residuals",
]


def plot_joint_angles(
    ax: Axes, t, q, *, reference=None, reference_label: str = "desired"
) -> list[Line2D]:
    """Plot joint angles over time, in degrees.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    q : array_like, shape (N, 3)
        Joint angles in rad (converted with ``np.rad2deg`` for display).
    reference : array_like, shape (3,) or (N, 3), optional
        Desired joint angles in rad, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
        ``q1, q2, q3``, followed by the three reference lines if given.
    """
    return _plot_series(ax, t, q, name="q", labels=_indexed("q"), colors=JOINT_COLORS,
                        ylabel="joint angle [deg]", scale=np.rad2deg, reference=reference,
                        reference_label=reference_label,
                        width=3)


def plot_joint_velocities(
    ax: Axes, t, dq, *, reference=None, reference_label: str = "desired"
) -> list[Line2D]:
    """Plot joint velocities over time, in degrees per second.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    dq : array_like, shape (N, 3)
        Joint velocities in rad/s.
    reference : array_like, shape (3,) or (N, 3), optional
        Desired joint velocities in rad/s, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
    """
    return _plot_series(ax, t, dq, name="dq", labels=_indexed(r"\dot{q}"), colors=JOINT_COLORS,
                        ylabel="joint velocity [deg/s]", scale=np.rad2deg, reference=reference,
                        reference_label=reference_label,
                        width=3)


def plot_torques(
    ax: Axes,
    t,
    tau,
    *,
    labels: Sequence[str] | None = None,
    reference=None,
    reference_label: str = "desired",
) -> list[Line2D]:
    """Plot joint torques over time, in N m.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    tau : array_like, shape (N, 3)
        Joint torques in N m.
    labels : 3 str, optional
        Legend entries; ``tau_1, tau_2, tau_3`` by default.
    reference : array_like, shape (3,) or (N, 3), optional
        Values drawn dashed (for example the torque of another controller part).
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
    """
    labels = _indexed(r"\tau") if labels is None else strings("labels", labels, 3)
    return _plot_series(ax, t, tau, name="tau", labels=labels, colors=JOINT_COLORS,
                        ylabel="joint torque [N m]", reference=reference,
                        reference_label=reference_label, width=3)


def plot_tcp_position(
    ax: Axes,
    t,
    x,
    *,
    reference=None,
    orientation: bool = False,
    reference_label: str = "desired",
) -> list[Line2D]:
    """Plot the TCP position ``x, y`` over time in m, optionally ``phi`` in degrees.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    x : array_like, shape (N, 2) or (N, 3)
        TCP position in m, optionally followed by the orientation ``phi`` in rad
        (as returned by :meth:`Arm.forward_kinematics`).
    reference : array_like, shape (k,) or (N, k), optional
        Desired values with the same columns as ``x``, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").
    orientation : bool, default False
        Also plot ``phi`` in degrees, on a twin y axis on the right (needs
        three columns in ``x``). Use :func:`plot_tcp_orientation` for a
        separate axes instead.

    Returns
    -------
    list of Line2D
        ``x, y`` (then ``phi``), followed by the reference lines if given.
        With ``orientation=True`` the twin axes is ``lines[2].axes``.
    """
    _check_axes(ax)
    t = time_samples("t", t)
    x = series("x", x, (2, 3), len(t))
    if check_flag("orientation", orientation) and x.shape[1] != 3:
        raise ValueError(f"orientation=True needs x of shape (N, 3) with phi, got {x.shape}")
    ref = None if reference is None else constant_or_series("reference", reference, len(t),
                                                             x.shape[1])
    position = _draw(ax, t, x[:, :2], _indexed_xy(), CARTESIAN_COLORS[:2],
                     None if ref is None else ref[:, :2], reference_label)
    _decorate(ax, "TCP position [m]")
    handles = position.values + position.proxy
    lines = position.values
    if orientation:
        twin = ax.twinx()
        phi = _draw(twin, t, np.rad2deg(x[:, 2:]), [r"$\varphi$"], CARTESIAN_COLORS[2:],
                    None if ref is None else np.rad2deg(ref[:, 2:]), reference_label)
        twin.set_ylabel(r"TCP orientation $\varphi$ [deg]", color=CARTESIAN_COLORS[2])
        lines = lines + phi.values
        handles = position.values + phi.values + position.proxy
        position.references += phi.references
    _legend(ax, handles, outside=not orientation)
    return lines + position.references


def plot_tcp_orientation(
    ax: Axes, t, phi, *, reference=None, reference_label: str = "desired"
) -> list[Line2D]:
    """Plot the TCP orientation ``phi`` over time, in degrees.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    phi : array_like, shape (N,)
        TCP orientation in rad (not wrapped: continuous along the motion).
    reference : float or array_like, shape (N,), optional
        Desired orientation in rad, drawn dashed.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").

    Returns
    -------
    list of Line2D
    """
    return _plot_series(ax, t, phi, name="phi", labels=[r"$\varphi$"],
                        colors=CARTESIAN_COLORS[2:], ylabel=r"TCP orientation $\varphi$ [deg]",
                        scale=np.rad2deg, reference=reference,
                        reference_label=reference_label, width=1)


def plot_errors(
    ax: Axes,
    t,
    values,
    *,
    labels: str | Sequence[str],
    unit: str,
    quantity: str = "error",
    xlabel: str = _TIME_LABEL,
    reference=None,
    reference_label: str = "desired",
    colors: Sequence | None = None,
) -> list[Line2D]:
    """Plot any error signal(s) over time or over iterations.

    The y label reads ``"<quantity> [<unit>]"``. Values are plotted as given:
    convert angles yourself (``np.rad2deg``) and pass ``unit="deg"``.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s, or iteration numbers (then pass ``xlabel="iteration"``).
    values : array_like, shape (N,) or (N, k)
        The signals, one column each.
    labels : str or k str
        Legend entries, one per column.
    unit : str
        Unit of the values, e.g. ``"m"``, ``"deg"``, ``"N m"``.
    quantity : str, default "error"
        What is plotted, for the y label.
    xlabel : str, default "time [s]"
    reference : array_like, shape (k,) or (N, k), optional
        Values drawn dashed in the same colours.
    reference_label : str, default "desired"
        Legend entry of the dashed lines (e.g. "rest pose", "by differences").
    colors : k colours, optional
        Defaults to :data:`JOINT_COLORS` for up to three columns.

    Returns
    -------
    list of Line2D

    Examples
    --------
    Task 11's error norm per iteration, on a log scale::

        plot_errors(ax, np.arange(len(norms)), norms, labels="Newton", unit="m",
                    quantity="|e|", xlabel="iteration")
        ax.set_yscale("log")
    """
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"unit must be a non-empty string such as 'm' or 'deg', got {unit!r}")
    k = series("values", values, None).shape[1]
    labels = strings("labels", [labels] if isinstance(labels, str) else labels, k)
    if colors is None:
        colors = JOINT_COLORS if k <= 3 else [f"C{i % 10}" for i in range(k)]
    elif len(colors) != k:
        raise ValueError(f"colors must have {k} entries (one per column), got {len(colors)}")
    return _plot_series(ax, t, values, name="values", labels=labels, colors=colors,
                        ylabel=f"{quantity} [{unit}]", reference=reference,
                        reference_label=reference_label, width=k,
                        xlabel=xlabel)


def plot_energy(ax: Axes, t, kinetic, potential, total=None) -> list[Line2D]:
    r"""Plot kinetic, potential and total energy over time, in J.

    .. math:: E = T + U

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    kinetic, potential : array_like, shape (N,)
        Kinetic energy :math:`T` and potential energy :math:`U` in J.
    total : array_like, shape (N,), optional
        Total energy in J; ``kinetic + potential`` if omitted.

    Returns
    -------
    list of Line2D
        Kinetic, potential, total.
    """
    t = time_samples("t", t)
    kinetic = series("kinetic", kinetic, 1, len(t))
    potential = series("potential", potential, 1, len(t))
    if total is None:
        total = kinetic + potential
    else:
        total = series("total", total, 1, len(t))
    values = np.hstack([kinetic, potential, total])
    return _plot_series(ax, t, values, name="energy", colors=ENERGY_COLORS, width=3,
                        labels=["kinetic $T$", "potential $U$", "total $T + U$"],
                        ylabel="energy [J]")


def plot_cases(
    ax: Axes,
    t,
    cases,
    *,
    unit: str,
    quantity: str,
    xlabel: str = _TIME_LABEL,
    colors=None,
    styles=None,
    log: bool | str = False,
    floor: float | None = None,
    ylim: tuple[float, float] | None = None,
    title: str | None = None,
    legend: str | None = "outside",
    levels=None,
) -> list[Line2D]:
    """Plot one quantity for several named cases (runs, variants, methods) in one axes.

    One line per case, labelled with its name; the y label reads
    ``"<quantity> [<unit>]"``. Values are plotted as given (convert angles or
    scale to mm yourself).

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s, or any other non-decreasing abscissa (then pass ``xlabel``).
    cases : mapping of str to array_like, shape (N,)
        Case name -> values at ``t``, drawn in the mapping's order. NaN values are
        left out (a gap in the line, e.g. where a formula failed); inf is refused.
    unit : str
        Unit of the values, e.g. ``"mm"``, ``"m$^2$"``, ``"-"``.
    quantity : str
        What is plotted, for the y label.
    xlabel : str, default "time [s]"
    colors : mapping of str to colour, or sequence of colours, optional
        By case name or one per case; Matplotlib's cycle ``C0, C1, ...`` by default.
    styles : mapping of str to dict or str, or list of them, optional
        Extra Line2D keywords by case name, e.g. ``{"linearised": {"ls": "--", "lw": 1.0}}``,
        or just a line style such as ``"--"`` (default: solid, width 1.6); or a list with
        one entry per case, in order (``None`` or ``{}`` for the default).
    log : bool or {"x", "y", "xy"}, default False
        Logarithmic axes: True or "y" for the y axis, "x" for x, "xy" for both.
    floor : float, optional
        Values below it are drawn at ``floor`` (e.g. zeros, or errors below the
        integration accuracy, on a log axis). Must be positive.
    ylim : (float, float), optional
        Limits of the y axis.
    title : str, optional
        Axes title (font size 10).
    legend : str or None, default "outside"
        "outside" puts the legend to the right of the axes, a Matplotlib
        location such as ``"upper left"`` inside it, None draws none. It lists
        every labelled artist of the axes, so markers or lines drawn before
        (e.g. a threshold) appear in it too.
    levels : mapping of str to float, optional
        Constant values of the quantity (a target, a threshold, a design value),
        label -> value in the unit of the cases: each is drawn as a thin dashed
        grey line across the axes, listed in the legend after the cases (a label
        starting with "_" is left out of it). ``styles`` restyles a level by its
        label, e.g. ``{"m0": {"color": "C1", "ls": ":"}}``.

    Returns
    -------
    list of Line2D
        One per case, in order, then one per level.

    Examples
    --------
    The deviation of two runs from their target, in mm on a log scale::

        plot_cases(ax, t, {"off": e_off * 1e3, "on": e_on * 1e3}, unit="mm",
                   quantity="TCP deviation", log=True, floor=1e-6)
    """
    _check_axes(ax)
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"unit must be a non-empty string such as 'm' or 'deg', got {unit!r}")
    t = time_samples("t", t)
    if not hasattr(cases, "items") or len(cases) == 0:
        raise ValueError(f"cases must be a non-empty mapping name -> values, got {cases!r}")
    names = [str(name) for name in cases]
    values = [_case_values(f"cases[{name!r}]", v, len(t)) for name, v in zip(names,
                                                                            cases.values())]
    if colors is None:
        colors = [f"C{i % 10}" for i in range(len(names))]
    elif hasattr(colors, "items"):
        missing = [name for name in cases if name not in colors]
        if missing:
            raise ValueError(f"colors has no entry for the case(s) {missing}")
        colors = [colors[name] for name in cases]
    elif len(colors) != len(names):
        raise ValueError(f"colors must have {len(names)} entries (one per case), "
                         f"got {len(colors)}")
    styles = {} if styles is None else styles
    if isinstance(styles, (list, tuple)):
        if len(styles) != len(names):
            raise ValueError(f"styles must have {len(names)} entries (one per case), "
                             f"got {len(styles)}")
        styles = {key: {} if style is None else style for key, style in zip(cases, styles)}
    if not hasattr(styles, "items"):
        raise ValueError(f"styles must be a mapping name -> dict of line keywords, or a list "
                         f"of them, got {styles!r}")
    if log not in (False, True, "x", "y", "xy"):
        raise ValueError(f"log must be False, True, 'x', 'y' or 'xy', got {log!r}")
    if floor is not None:
        floor = float(floor)
        if not floor > 0.0:
            raise ValueError(f"floor must be positive, got {floor}")
        values = [np.maximum(v, floor) for v in values]
    lines = []
    for name, key, v, color in zip(names, cases, values, colors):
        style = styles.get(key, {})
        style = {"lw": 1.6, **({"ls": style} if isinstance(style, str) else style)}
        lines.append(ax.plot(t, v, color=color, label=name, **style)[0])
    if levels is not None and not hasattr(levels, "items"):
        raise ValueError(f"levels must be a mapping label -> value, got {levels!r}")
    for label, level in ({} if levels is None else levels).items():
        level = finite_number(f"levels[{label!r}]", level, unit)
        style = styles.get(label, {})
        style = {"color": "0.3", "ls": "--", "lw": 1.0,
                 **({"ls": style} if isinstance(style, str) else style)}
        lines.append(ax.axhline(level, label=str(label), **style))
    if log in (True, "y", "xy"):
        ax.set_yscale("log")
    if log in ("x", "xy"):
        ax.set_xscale("log")
    if ylim is not None:
        ax.set_ylim(*ylim)
    _decorate(ax, f"{quantity} [{unit}]", xlabel)
    if title is not None:
        ax.set_title(title, fontsize=10)
    if legend == "outside":
        _legend(ax, None, outside=True)
    elif legend is not None:
        ax.legend(loc=legend, fontsize=9)
    return lines


def plot_error_histories(ax: Axes, results, *, colors=None, styles=None,
                         tol: float | None = None, quantity: str = "$|e_k|$",
                         unit: str = "m, rad", title: str | None = None,
                         legend: str | None = "outside") -> list[Line2D]:
    r"""The error norm of iterative solver runs over the iterations, on a log scale.

    One line per run, :math:`\|e_k\|` over the iteration number
    :math:`k = 0, 1, \dots` (drawn with :func:`plot_cases`); each line ends
    where its run stopped. A run that did not succeed gets the label of its
    status appended to its legend entry (``"<name>: stopped, <status>"``), and
    one that stopped at its first iterate is drawn as a single big cross.

    Parameters
    ----------
    ax : Axes
    results : mapping of str to result
        Legend entry -> run, e.g. an :class:`~planar3dof.ik.IKResult`. A run
        must have ``error_norms`` (array (k + 1,), the error norm at every
        iterate: m and rad weighted alike for the inverse kinematics) and may
        have ``success`` (bool) and ``status`` (with a ``label``).
    colors, styles : optional
        As in :func:`plot_cases`, by the keys of ``results``.
    tol : float, optional
        The stopping tolerance, a dotted grey line (listed last in the legend).
    quantity : str, default "$|e_k|$"
        What is plotted, for the y label "<quantity> [<unit>]".
    unit : str, default "m, rad"
        Unit of the error norms.
    title : str, optional
        Axes title (font size 10).
    legend : str or None, default "outside"
        As in :func:`plot_cases`.

    Returns
    -------
    list of Line2D
        One per run, in order.
    """
    _check_axes(ax)
    if not hasattr(results, "items") or len(results) == 0:
        raise ValueError(f"results must be a non-empty mapping name -> run, got {results!r}")
    norms = {}
    for name, result in results.items():
        if not hasattr(result, "error_norms"):
            raise ValueError(f"results[{name!r}] must have error_norms (e.g. an ik.IKResult), "
                             f"got {type(result).__name__}")
        norms[name] = series(f"results[{name!r}].error_norms", result.error_norms, 1)[:, 0]
    styles = {} if styles is None else styles
    if not hasattr(styles, "items"):
        raise ValueError(f"styles must be a mapping name -> dict of line keywords, got {styles!r}")
    length = max(len(v) for v in norms.values())
    labels, cases, case_styles = {}, {}, {}
    for name, v in norms.items():
        result = results[name]
        labels[name] = label = (str(name) if getattr(result, "success", True)
                                else f"{name}: stopped, {result.status.label}")
        cases[label] = np.concatenate([v, np.full(length - len(v), np.nan)])
        style = styles.get(name, {})
        style = {"ls": style} if isinstance(style, str) else dict(style)
        case_styles[label] = style | ({"marker": "X", "ms": 11} if len(v) == 1 else {})
    if hasattr(colors, "items"):
        colors = {labels.get(name, name): c for name, c in colors.items()}
    lines = plot_cases(ax, np.arange(length), cases, unit=unit, quantity=quantity,
                       xlabel="iteration k [-]", colors=colors, styles=case_styles, log=True,
                       title=title, legend=None)
    if tol is not None:
        tol = positive("tol", tol)
        ax.axhline(tol, color="0.4", lw=1.0, ls=":", label=f"tolerance {tol:g}")
    if legend == "outside":
        _legend(ax, None, outside=True)
    elif legend is not None:
        ax.legend(loc=legend, fontsize=9)
    return lines


def plot_columns(axes, t, cases, *, quantities, unit, target=None,
                 target_label: str = "desired", colors=None, titles=None,
                 legend: str | None = "outside") -> list[list[Line2D]]:
    """One panel per signal (joint, TCP coordinate) with one line per case in each.

    Panel ``k`` shows column ``k`` of every case, drawn with :func:`plot_cases`,
    and, if ``target`` is given, the target of that column as a thin dashed
    grey line (for a step response: where each signal should end up).

    Parameters
    ----------
    axes : sequence of k Axes
        One per column, e.g. the three rows of ``task_figure(n, title, nrows=3)``.
    t : array_like, shape (N,)
        Time in s.
    cases : mapping of str to array_like, shape (N, k)
        Case name -> signals, one column per panel (angles already in degrees
        if ``unit`` says so), drawn in the mapping's order.
    quantities : sequence of k str
        What each panel shows, for its y label, e.g. ``["$q_1$", "$q_2$", "$q_3$"]``.
    unit : str or sequence of k str
        Unit of the values, one for all panels or one per panel.
    target : array_like, shape (k,) or (N, k), optional
        The target of each column, constant or over time.
    target_label : str, default "desired"
        Legend entry of the target line.
    colors : sequence of colours, optional
        One per case; Matplotlib's cycle ``C0, C1, ...`` by default.
    titles : sequence of k str, optional
        Title of each panel (font size 10).
    legend : str or None, default "outside"
        As in :func:`plot_cases`, for every panel.

    Returns
    -------
    list of list of Line2D
        Per panel, the lines of the cases in order (then the target line).
    """
    axes = list(np.ravel(axes)) if isinstance(axes, np.ndarray) else list(axes)
    k = len(axes)
    t = time_samples("t", t)
    if not hasattr(cases, "items") or len(cases) == 0:
        raise ValueError(f"cases must be a non-empty mapping name -> values (N, {k}), "
                         f"got {cases!r}")
    values = {str(name): series(f"cases[{name!r}]", v, k, len(t)) for name, v in cases.items()}
    quantities = strings("quantities", quantities, k)
    units = [unit] * k if isinstance(unit, str) else strings("unit", unit, k)
    titles = [None] * k if titles is None else strings("titles", titles, k)
    colors = [f"C{i % 10}" for i in range(len(values))] if colors is None else list(colors)
    if len(colors) != len(values):
        raise ValueError(f"colors must have {len(values)} entries (one per case), "
                         f"got {len(colors)}")
    if target is not None:
        target = constant_or_series("target", target, len(t), k)
        colors.append("0.3")
    lines = []
    for j, ax in enumerate(axes):
        panel = {name: v[:, j] for name, v in values.items()}
        if target is not None:
            panel[target_label] = target[:, j]
        lines.append(plot_cases(ax, t, panel, unit=units[j], quantity=quantities[j],
                                colors=colors, styles={target_label: {"ls": "--", "lw": 1.0}},
                                title=titles[j], legend=legend))
    return lines


def plot_quaternion(
    ax: Axes,
    t,
    q,
    *,
    components: Sequence[int] = (0, 1, 2, 3),
    xlabel: str = _TIME_LABEL,
    title: str | None = None,
    legend: str | None = "lower left",
) -> list[Line2D]:
    r"""Plot the components of unit quaternions :math:`[\eta, \epsilon_1, \epsilon_2, \epsilon_3]`.

    Over time, or over any other abscissa (an angle of a sweep). :math:`\eta`
    is drawn black and bold, :math:`\epsilon_1, \epsilon_2, \epsilon_3` in
    :data:`CARTESIAN_COLORS`, dashed, dotted and solid, so that components lying
    on top of each other (for a turn about z, :math:`\epsilon_1 = \epsilon_2 = 0`)
    stay apart in the legend and in print.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s, or another non-decreasing abscissa (then pass ``xlabel``).
    q : array_like, shape (N, 4)
        Quaternions, scalar first (dimensionless).
    components : sequence of int, default (0, 1, 2, 3)
        Which components to draw (0 is :math:`\eta`, 3 is :math:`\epsilon_3`).
    xlabel : str, default "time [s]"
    title : str, optional
        Axes title (font size 10).
    legend : str or None, default "lower left"
        As in :func:`plot_cases`.

    Returns
    -------
    list of Line2D
        One per drawn component.
    """
    t = time_samples("t", t)
    q = series("q", q, 4, len(t))
    picked = [int(i) for i in components]
    if not picked or any(i not in (0, 1, 2, 3) for i in picked) or len(set(picked)) < len(picked):
        raise ValueError(f"components must be distinct indices out of 0, 1, 2, 3, got "
                         f"{components!r}")
    labels = [r"$\eta$", r"$\epsilon_1$", r"$\epsilon_2$", r"$\epsilon_3$"]
    colors = ["k", *CARTESIAN_COLORS]
    styles = [{"lw": 2.0}, {"ls": "--", "lw": 1.4}, {"ls": ":", "lw": 1.4}, {"lw": 2.0}]
    return plot_cases(ax, t, {labels[i]: q[:, i] for i in picked}, unit="-",
                      quantity="quaternion", xlabel=xlabel, colors=[colors[i] for i in picked],
                      styles={labels[i]: styles[i] for i in picked}, title=title, legend=legend)


def mark_times(axes, times, *, color="0.6", ls: str = ":", lw: float = 0.9) -> list[Line2D]:
    """Mark event times (or any x positions) with thin vertical lines on one or several axes.

    For the start and end of a move, a switch, an impact, a threshold crossing;
    the lines are drawn behind the data.

    Parameters
    ----------
    axes : Axes or iterable of Axes
        For example ``axes[:, 0]`` of a :func:`task_figure`.
    times : float or array_like, shape (k,)
        The x positions, in the unit of the x axis (s for time series).
    color, ls, lw
        Line colour, style and width.

    Returns
    -------
    list of Line2D
        ``k`` lines per axes.
    """
    axes = [axes] if isinstance(axes, Axes) else list(np.ravel(np.asarray(axes, dtype=object)))
    if not axes:
        raise ValueError("axes must be an Axes or a non-empty collection of Axes")
    for ax in axes:
        _check_axes(ax)
    times = series("times", np.atleast_1d(times), 1)[:, 0]
    return [ax.axvline(x, color=color, ls=ls, lw=lw, zorder=0) for ax in axes for x in times]


def mark_intervals(axes, intervals, *, labels=None, color="0.85", alpha: float = 0.5) -> list:
    """Shade intervals of the x axis (a push, a contact, a hold) on one or several axes.

    The shading is drawn behind the data; the optional labels are written
    centred over each interval (as seen: on a logarithmic x axis, set before
    the call, at the geometric mean of its ends), just below the top of each axes.

    Parameters
    ----------
    axes : Axes or iterable of Axes
        For example ``axes[:, 0]`` of a :func:`task_figure`.
    intervals : array_like, shape (k, 2)
        Start and end of each interval in the unit of the x axis (s for time
        series), start before end.
    labels : k str, optional
        One label per interval.
    color : colour, default light grey
    alpha : float in [0, 1], default 0.5
        Opacity of the shading.

    Returns
    -------
    list of Polygon
        ``k`` shadings per axes, axes by axes.

    Examples
    --------
    Two pushes of 1 s, with their names::

        mark_intervals(ax, [[0.5, 1.5], [2.5, 3.5]], labels=["along x", "along y"])
    """
    axes = [axes] if isinstance(axes, Axes) else list(np.ravel(np.asarray(axes, dtype=object)))
    if not axes:
        raise ValueError("axes must be an Axes or a non-empty collection of Axes")
    for ax in axes:
        _check_axes(ax)
    spans = series("intervals", intervals, 2)
    if np.any(spans[:, 1] <= spans[:, 0]):
        raise ValueError(f"intervals must have each start before its end, got {spans.tolist()}")
    if labels is not None:
        labels = strings("labels", labels, len(spans))
    alpha = unit_interval("alpha", alpha)
    shaded = []
    for ax in axes:
        for k, (a, b) in enumerate(spans):
            shaded.append(ax.axvspan(a, b, color=color, alpha=alpha, lw=0, zorder=0))
            if labels is not None:  # centred as seen: the geometric mean on a log axis
                middle = np.sqrt(a * b) if ax.get_xscale() == "log" and a > 0 else 0.5 * (a + b)
                ax.text(middle, 0.96, labels[k], transform=ax.get_xaxis_transform(),
                        ha="center", va="top", fontsize=9)
    return shaded


def zoom_inset(ax: Axes, lines, bounds=(0.56, 0.2, 0.41, 0.5), *, xlim=None, ylim=None,
               title: str = "zoom") -> Axes:
    """A magnified copy of some lines of ``ax`` in an inset axes.

    Each line is drawn again in the inset with its data, colour, style and
    width; horizontal and vertical lines (``axhline``, ``axvline``) stay lines
    across the whole inset. Unless ``xlim`` and ``ylim`` are given, the inset's
    limits fit the copied lines, so a small detail next to a large one gets
    the whole inset.

    Parameters
    ----------
    ax : Axes
    lines : iterable of Line2D
        Lines drawn in ``ax``, e.g. those returned by :func:`plot_errors`.
    bounds : (float, float, float, float), default (0.56, 0.2, 0.41, 0.5)
        Left, bottom, width and height of the inset in fractions of ``ax``.
    xlim, ylim : (float, float), optional
        Limits of the inset, in data units.
    title : str, default "zoom"
        Title of the inset (give the unit, e.g. ``"zoom [deg]"``).

    Returns
    -------
    Axes
        The inset.
    """
    _check_axes(ax)
    lines = list(lines)
    if not lines or not all(isinstance(line, Line2D) and line.axes is ax for line in lines):
        raise ValueError("lines must be one or more Line2D drawn in ax")
    bounds = vector("bounds", bounds, 4, "axes fractions (left, bottom, width, height)")
    if np.any(bounds[2:] <= 0.0):
        raise ValueError(f"bounds must have a positive width and height, got {bounds.tolist()}")
    inset = ax.inset_axes(bounds)
    for line in lines:
        style = dict(color=line.get_color(), lw=line.get_linewidth(), ls=line.get_linestyle())
        x, y = line.get_data()
        if line.get_transform() == ax.get_yaxis_transform():  # axhline: x in axes fractions
            inset.axhline(y[0], **style)
        elif line.get_transform() == ax.get_xaxis_transform():  # axvline
            inset.axvline(x[0], **style)
        else:
            inset.plot(x, y, **style)
    if xlim is not None:
        inset.set_xlim(*vector("xlim", xlim, 2))
    if ylim is not None:
        inset.set_ylim(*vector("ylim", ylim, 2))
    inset.set_title(str(title), fontsize=9)
    inset.tick_params(labelsize=9)
    inset.grid(True, alpha=0.35)
    return inset


#: Line styles of the reference marks of :func:`plot_sweep`, in order.
_MARK_STYLES = ("-", ":", "-.", (0, (5, 2, 1, 2, 1, 2)), "--")


def plot_sweep(ax: Axes, values, counts, ok, *, cap: float, xlabel: str, ylabel: str,
               marks=None, ok_label: str = "converged", failed_label: str | None = None,
               log: bool = True) -> list[Line2D]:
    """The outcome of a parameter sweep: a count per swept value, with the failures marked.

    For example the iterations an iterative solver needs, over its gain. The
    runs that succeeded are dots joined by a line; those that failed are
    crosses drawn at ``cap``, the limit they ran into. Reference values of
    the parameter (bounds, an optimum) are vertical black lines in distinct
    styles, each listed in the legend with its value.

    Parameters
    ----------
    ax : Axes
    values : array_like, shape (n,)
        The swept parameter, in the unit of ``xlabel``.
    counts : array_like, shape (n,)
        The count of each run (only those of successful runs are drawn).
    ok : array_like of bool, shape (n,)
        Which runs succeeded.
    cap : float
        Where the failed runs are drawn (e.g. the iteration limit).
    xlabel, ylabel : str
        Axis labels, "quantity [unit]".
    marks : mapping of str to float, optional
        Label -> parameter value of each reference line (at most 5).
    ok_label : str, default "converged"
    failed_label : str, optional
        Legend entry of the crosses; ``"failed (drawn at <cap>)"`` by default.
    log : bool, default True
        Logarithmic y axis.

    Returns
    -------
    list of Line2D
        The line of successful runs, the crosses, then the reference lines.
    """
    _check_axes(ax)
    values = series("values", values, 1)[:, 0]
    counts = series("counts", counts, 1, len(values), times="values")[:, 0]
    ok = np.asarray(ok)
    if ok.dtype != bool or ok.shape != values.shape:
        raise ValueError(f"ok must be an array of bool of shape {values.shape}, got dtype "
                         f"{ok.dtype} and shape {ok.shape}")
    cap = float(series("cap", [cap], 1)[0, 0])
    marks = {} if marks is None else marks
    if not hasattr(marks, "items") or len(marks) > len(_MARK_STYLES):
        raise ValueError(f"marks must be a mapping label -> value with at most "
                         f"{len(_MARK_STYLES)} entries, got {marks!r}")
    check_flag("log", log)
    failed_label = f"failed (drawn at {cap:g})" if failed_label is None else str(failed_label)
    lines = [ax.plot(values[ok], counts[ok], "o-", color=JOINT_COLORS[0], ms=4,
                     label=str(ok_label))[0],
             ax.plot(values[~ok], np.full(int((~ok).sum()), cap), "x",
                     color=CARTESIAN_COLORS[0], ms=7, mew=1.8, label=failed_label)[0]]
    for (label, value), style in zip(marks.items(), _MARK_STYLES):
        value = float(series(f"marks[{label!r}]", [value], 1)[0, 0])
        lines.append(ax.axvline(value, color="black", ls=style, lw=1.2,
                                label=f"{label} ({value:.3g})"))
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    _legend(ax, lines, outside=True)
    return lines


def plot_residuals(ax: Axes, t, r, *, true=None, threshold=None, detection=None, contact=None,
                   joints=(0, 1, 2), quantity: str = "residual $r$", title: str | None = None,
                   legend: str | None = "outside", width: float = 1.4) -> list[Line2D]:
    r"""Plot an observer's residuals per joint, with the true external torque and thresholds.

    The residual :math:`r_i` (an estimate of the external joint torque
    :math:`\tau_{ext,i}`) is drawn solid in the joint's colour, the true torque
    (which only a simulation knows) dashed in the same colour, the detection
    thresholds :math:`\pm\bar r_i` dotted in the same colour, the time of a
    detection as a dash-dotted black vertical line and the time of a contact
    shaded light red behind the curves. The y label reads ``"<quantity> [N m]"``.

    Parameters
    ----------
    ax : Axes
    t : array_like, shape (N,)
        Time in s.
    r : array_like, shape (N, 3)
        Residuals in N m (e.g. ``result.signals["r"]``).
    true : array_like, shape (N, 3), optional
        The true external joint torque in N m (``result.tau_ext``).
    threshold : float or array_like, shape (3,), optional
        Positive detection thresholds :math:`\bar r` in N m.
    detection : float, optional
        Time of a detection in s.
    contact : (float, float), optional
        Start and end of a contact (or any event) in s, start before end.
    joints : sequence of int, default (0, 1, 2)
        The joints to draw, counted from 0 next to the base (e.g. ``[1]`` for a
        panel of joint 2 alone).
    quantity : str, default "residual $r$"
        What is plotted, for the y label.
    title : str, optional
        Axes title (font size 10).
    legend : str or None, default "outside"
        "outside" puts the legend to the right of the axes, a Matplotlib
        location such as ``"upper left"`` inside it, None draws none (e.g. for
        one legend of the whole figure from the returned handles).
    width : float, default 1.4
        Line width of the residuals (thinner for noisy ones).

    Returns
    -------
    list of Line2D
        The legend's entries: the residual lines, one per drawn joint in the
        order of ``joints``, then the entries of the true torque, the
        thresholds and the detection, those that are drawn.

    Examples
    --------
    A run with an observer and a detector (Task 23)::

        plot_residuals(ax, result.t, result.signals["r"], true=result.tau_ext,
                       threshold=[1.0, 1.0, 0.5], detection=detection_of(result).time)

    Several panels with one legend below them::

        for ax, name in zip(axes, names):
            handles = plot_residuals(ax, t, result.signals[name], legend=None)
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles))
    """
    _check_axes(ax)
    t = time_samples("t", t)
    r = series("r", r, 3, len(t))
    picked = list(joints) if isinstance(joints, Sequence) and not isinstance(joints, str) else []
    if not picked or len(set(picked)) != len(picked) or not all(
            isinstance(i, (int, np.integer)) and not isinstance(i, bool) and 0 <= i <= 2
            for i in picked):
        raise ValueError(f"joints must be distinct joint indices 0, 1 or 2, got {joints!r}")
    true = None if true is None else series("true", true, 3, len(t))
    level = None if threshold is None else per_joint("threshold", threshold,
                                                     "a positive threshold in N m")
    if detection is not None:
        detection = finite_number("detection", detection, "s")
    width = positive("width", width, "points")
    if contact is not None:
        contact = vector("contact", contact, 2, "times in s (start, end)")
        if not contact[1] > contact[0]:
            raise ValueError(f"contact must be (start, end) with start before end, got "
                             f"{contact.tolist()}")
        ax.axvspan(*contact, color="tab:red", alpha=0.07, lw=0, zorder=0)
    lines, handles = [], []
    for i in picked:
        lines.append(ax.plot(t, r[:, i], color=JOINT_COLORS[i], lw=width, label=f"$r_{i + 1}$")[0])
        if true is not None:
            ax.plot(t, true[:, i], color=JOINT_COLORS[i], lw=1.2, ls="--", label="_nolegend_")
        if level is not None:
            for sign in (-1.0, 1.0):
                ax.axhline(sign * level[i], color=JOINT_COLORS[i], lw=0.9, ls=":", zorder=0)
    if true is not None:
        handles.append(Line2D([], [], color="0.35", lw=1.2, ls="--",
                              label=r"true $\tau_{ext}$"))
    if level is not None:
        handles.append(Line2D([], [], color="0.35", lw=0.9, ls=":", label=r"$\pm$ threshold"))
    if detection is not None:
        handles.append(ax.axvline(detection, color="k", lw=1.1, ls="-.", label="detection"))
    _decorate(ax, f"{quantity} [N m]")
    if title is not None:
        ax.set_title(title, fontsize=10)
    if legend == "outside":
        _legend(ax, lines + handles, outside=True)
    elif legend is not None:
        ax.legend(handles=lines + handles, loc=legend, fontsize=9)
    return lines + handles


@dataclass
class _Drawn:
    values: list[Line2D]
    references: list[Line2D]
    proxy: list[Line2D]


def _plot_series(ax, t, values, *, name, labels, colors, ylabel, width, scale=None,
                 reference=None, reference_label="desired",
                 xlabel=_TIME_LABEL) -> list[Line2D]:
    """Validate, convert, draw and decorate one family of time series."""
    _check_axes(ax)
    t = time_samples("t", t)
    values = series(name, values, width, len(t))
    ref = None if reference is None else constant_or_series("reference", reference, len(t),
                                                             width)
    if scale is not None:
        values = scale(values)
        ref = None if ref is None else scale(ref)
    drawn = _draw(ax, t, values, labels, colors, ref, reference_label)
    _decorate(ax, ylabel, xlabel)
    if xlabel != _TIME_LABEL and np.all(t == np.round(t)):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # iteration numbers
    _legend(ax, drawn.values + drawn.proxy, outside=True)
    return drawn.values + drawn.references


def _draw(ax, t, values, labels, colors, ref, reference_label="desired") -> _Drawn:
    lines = [ax.plot(t, values[:, i], color=colors[i], lw=1.6, label=labels[i])[0]
             for i in range(values.shape[1])]
    references, proxy = [], []
    if ref is not None:
        references = [ax.plot(t, ref[:, i], color=colors[i], lw=1.3, ls="--",
                              label="_nolegend_")[0] for i in range(values.shape[1])]
        proxy = [Line2D([], [], color="0.35", lw=1.3, ls="--", label=str(reference_label))]
    return _Drawn(lines, references, proxy)


def _case_values(name: str, value, n: int) -> np.ndarray:
    """One case of :func:`plot_cases` as a float array (n,); NaN allowed (gaps), inf not."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from None
    series(name, np.where(np.isnan(a), 0.0, a), 1, n)  # shape, length and no inf
    return a.reshape(-1)
