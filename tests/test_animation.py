"""Tests of planar3dof.animation: frame timing, the written GIF and what its frames show."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from PIL import Image  # noqa: E402

from planar3dof import Arm  # noqa: E402
from planar3dof.animation import animate_motion, frame_times  # noqa: E402
from planar3dof.plotting import ARM_COLOR, PATH_COLOR, TARGET_COLOR  # noqa: E402
from strategies import random_arm  # noqa: E402


def swing(duration=2.0, n=201):
    """Joint 1 turns from 0 to pi: the stretched arm sweeps from +x over +y to -x."""
    t = np.linspace(0.0, duration, n)
    q = np.column_stack([np.pi * t / duration, np.zeros(n), np.zeros(n)])
    return t, q


def frames(path):
    with Image.open(path) as gif:
        out = []
        for k in range(gif.n_frames):
            gif.seek(k)
            out.append(np.asarray(gif.convert("RGB"), dtype=int))
            out[-1].flags.writeable = False
        return out, gif.info.get("duration")


def mask_of(image, color, tol=12):
    rgb = np.array(to_rgb(color)) * 255
    return np.all(np.abs(image - rgb) <= tol, axis=-1)


def test_frame_times_follow_fps_from_the_first_sample():
    t = np.linspace(1.0, 6.0, 77)
    times = frame_times(t, fps=20, max_frames=200)
    assert len(times) == 101
    np.testing.assert_allclose(np.diff(times), 0.05)
    assert times[0] == 1.0 and times[-1] == pytest.approx(6.0)
    # a duration that is not a whole number of frames: the last frame is before the end
    times = frame_times([0.0, 1.03], fps=10)
    np.testing.assert_allclose(times, np.arange(11) / 10)


def test_frame_times_are_spread_over_the_whole_motion_when_capped():
    times = frame_times(np.linspace(0.0, 30.0, 10), fps=20, max_frames=50)
    assert len(times) == 50
    assert times[0] == 0.0 and times[-1] == 30.0
    np.testing.assert_allclose(np.diff(times), 30.0 / 49)


def test_frame_times_of_a_single_sample():
    np.testing.assert_array_equal(frame_times([2.5]), [2.5])


@pytest.mark.parametrize(("kwargs", "name"), [({"fps": 0}, "fps"), ({"fps": np.nan}, "fps"),
                                              ({"max_frames": 1}, "max_frames"),
                                              ({"max_frames": 10.0}, "max_frames")])
def test_frame_times_reject_bad_rates(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name}"):
        frame_times([0.0, 1.0], **kwargs)


def test_gif_has_the_expected_frames_size_and_timing(tmp_path):
    t, q = swing(duration=5.0, n=501)
    open_before = plt.get_fignums()
    path = animate_motion(random_arm(0), t, q, tmp_path / "out" / "swing.gif", fps=20,
                          target=[0.5, 0.5, 0.3], title="Task 2 \u2013 test")
    assert path == tmp_path / "out" / "swing.gif"
    assert path.read_bytes()[:6] == b"GIF89a"
    assert path.stat().st_size < 1_500_000  # 5 s of motion
    images, duration = frames(path)
    assert len(images) == len(frame_times(t, 20)) == 101
    assert duration == 50  # ms per frame: 20 fps, played in real time
    assert plt.get_fignums() == open_before  # nothing left open in pyplot


def test_capped_gif_still_plays_in_real_time(tmp_path):
    t, q = swing(duration=8.0, n=81)
    path = animate_motion(Arm(), t, q, tmp_path / "long.gif", fps=25, max_frames=41)
    images, duration = frames(path)
    assert len(images) == 41
    assert duration * (len(images) - 1) == pytest.approx(8000, rel=0.01)


def test_frames_show_the_arm_where_it_is(tmp_path):
    """The arm's pixels move from the right half (q1 = 0) over the top to the left (q1 = pi)."""
    t, q = swing()
    path = animate_motion(Arm(), t, q, tmp_path / "swing.gif", fps=10, trail=True)
    images, _ = frames(path)
    assert len(images) == 21

    static = np.logical_and.reduce([mask_of(image, ARM_COLOR) for image in images])  # legend...

    def centroid(image):
        rows, cols = np.nonzero(mask_of(image, ARM_COLOR) & ~static)
        assert len(rows) > 300  # thick links, not a stray pixel
        return cols.mean(), rows.mean()

    (x0, y0), (xm, ym), (x1, y1) = (centroid(images[k]) for k in (0, 10, 20))
    assert x0 - x1 > 100  # from right to left, symmetric about the base
    assert abs((x0 + x1) / 2 - xm) < 10  # the middle frame points straight up ...
    assert ym < y0 - 50 and ym < y1 - 50  # ... above the horizontal ones (image rows go down)
    assert abs(y0 - y1) < 5
    # the trail of the TCP grows along the motion
    trail = [mask_of(images[k], PATH_COLOR).sum() for k in (1, 10, 20)]
    assert trail[0] < trail[1] < trail[2]
    # and without a trail there is none
    path = animate_motion(Arm(), t, q, tmp_path / "bare.gif", fps=10, trail=False)
    images, _ = frames(path)
    assert mask_of(images[-1], PATH_COLOR).sum() < 20


def test_a_still_arm_gives_frames_that_differ_only_in_the_clock(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    q = np.tile([0.3, -0.5, 0.8], (11, 1))
    path = animate_motion(random_arm(1), t, q, tmp_path / "still.gif", fps=10, trail=False)
    images, _ = frames(path)
    assert len(images) == 11
    changed = np.any(images[0] != images[-1], axis=-1)
    rows, cols = np.nonzero(changed)
    height, width = changed.shape
    assert 0 < len(rows)
    assert rows.max() < height / 4 and cols.max() < width / 2  # the clock, top left


def test_a_single_sample_gives_one_frame(tmp_path):
    path = animate_motion(Arm(), [0.0], [[0.1, 0.2, 0.3]], tmp_path / "one.gif",
                          target=[3.0, 0.0])  # a target out of reach is still drawn
    images, _ = frames(path)
    assert len(images) == 1
    height, width, _ = images[0].shape
    rows, cols = np.nonzero(mask_of(images[0], TARGET_COLOR, tol=30)[: int(0.85 * height)])
    assert len(rows) > 20  # in the axes, not only in the legend below them
    assert cols.min() > 0.75 * width  # far right, where x = 3 m is


@pytest.mark.parametrize(
    ("change", "name"),
    [({"path": "motion.png"}, "path"), ({"q": np.zeros((10, 3))}, "q"),
     ({"q": np.zeros((21, 2))}, "q"), ({"t": np.linspace(1, 0, 21)}, "t"),
     ({"target": [1.0]}, "target"), ({"fps": -1}, "fps"), ({"max_frames": 0}, "max_frames")],
)
def test_animate_motion_rejects_bad_input(tmp_path, change, name):
    t, q = swing(n=21)
    args = {"path": "motion.gif", "t": t, "q": q, **change}
    args["path"] = tmp_path / args["path"]
    with pytest.raises(ValueError, match=f"^{name}"):
        animate_motion(Arm(), args.pop("t"), args.pop("q"), args.pop("path"), **args)
    assert list(tmp_path.iterdir()) == []
