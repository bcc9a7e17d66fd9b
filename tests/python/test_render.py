"""Off-screen rendering from Python: frames as numpy arrays, the id buffer, golden
images, rasterizer threads and back ends, PNG files, movies, bad input."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import topocoll as tc
from golden_scenes import SCENES

GOLDEN = Path(__file__).parent / "golden"


@pytest.fixture(scope="module")
def renderer() -> tc.Renderer:
    return tc.Renderer((320, 240), backend="osmesa")


def test_a_frame_is_an_rgba_array_read_into_the_callers_buffer(renderer):
    s = tc.sheet(20, 2)
    image = renderer.render(s)
    assert image.shape == (240, 320, 4) and image.dtype == np.uint8 and image.flags.c_contiguous
    out = np.zeros((120, 160, 4), dtype=np.uint8)
    same = renderer.render(s, size=(160, 120), out=out)
    assert same is out and out[..., 3].min() == 255 and len(np.unique(out.reshape(-1, 4), axis=0)) > 10
    assert set(renderer.times) == {"build", "upload", "draw", "readback"}
    assert "Core Profile" in renderer.description


def test_the_id_buffer_names_the_cell_under_each_pixel(renderer):
    g = tc.grid(4, 2)  # x in [0, 4], y in [0, 2]; top view, half height 2 about y = 1
    camera = tc.Camera(position=(2, 1, 2), target=(2, 1, 0), up=(0, 1, 0), fov=90, projection="orthographic")
    ids = renderer.ids(g, camera, size=(400, 200))
    ys, xs = np.mgrid[0:200, 0:400]
    x, y = -2 + (xs + 0.5) * 8 / 400, 3 - (ys + 0.5) * 4 / 200
    inside = (x > 0.05) & (x < 3.95) & (y > 0.05) & (y < 1.95)
    interior = inside & (np.abs(x - np.round(x)) > 0.05) & (np.abs(y - np.round(y)) > 0.05)
    centres = np.array([g.points()[g.vertices_of(2, f)].mean(axis=0) for f in range(g.count(2))])
    expected = np.full(ids.shape, -1)
    for f, (cx, cy) in enumerate(centres):
        expected[interior & (np.floor(x) == np.floor(cx)) & (np.floor(y) == np.floor(cy))] = f
    assert np.array_equal(ids[interior], expected[interior])
    assert np.all(ids[(x < -0.05) | (x > 4.05) | (y < -0.05) | (y > 2.05)] == -1)
    r = tc.Renderer((400, 200), backend="osmesa")
    assert r.pick(g, 50 + 25, 50 + 25, camera) == int(expected[75, 75])


@pytest.mark.parametrize("name", sorted(SCENES))
def test_golden_images(renderer, name):
    """Equal to the kept picture up to the rasterizer's rounding: at most 0.5 % of the
    pixels differ by more than 8 levels in a channel."""
    image = SCENES[name](renderer)
    golden = tc.load_png(GOLDEN / f"{name}.png")
    assert image.shape == golden.shape
    differs = np.abs(image[..., :3].astype(int) - golden[..., :3].astype(int)).max(axis=2) > 8
    assert differs.mean() <= 0.005, f"{differs.mean():.2%} of the pixels differ (scripts/golden_images.py)"


def frame_bytes(env: dict[str, str]) -> bytes:
    code = (
        "import sys, topocoll as tc\n"
        f"r = tc.Renderer((320, 240), backend={env.pop('BACKEND', 'osmesa')!r})\n"
        "sys.stdout.buffer.write(r.render(tc.sheet(20, 2)).tobytes())\n"
        "sys.stdout.buffer.write(r.ids(tc.sheet(20, 2)).tobytes())\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, env={**os.environ, **env}, check=True)
    return done.stdout


def test_frames_are_the_same_on_one_and_two_rasterizer_threads_and_on_both_back_ends():
    one = frame_bytes({"LP_NUM_THREADS": "1"})
    assert len(one) == 320 * 240 * 4 + 320 * 240 * 8
    assert frame_bytes({"LP_NUM_THREADS": "2"}) == one
    assert frame_bytes({"BACKEND": "egl"}) == one


def test_png_files_and_jupyter(renderer, tmp_path):
    image = renderer.render(tc.icosahedron())
    tc.save_png(image, tmp_path / "a.png")
    back = tc.load_png(tmp_path / "a.png")
    assert np.array_equal(back[..., :3], image[..., :3]) and back[..., 3].min() == 255
    with pytest.raises(OSError):
        tc.save_png(image, tmp_path / "missing" / "b.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]
    png = tc.sheet(3, 1)._repr_png_()
    assert png is not None and png.startswith(b"\x89PNG\r\n\x1a\n")


def test_a_movie_of_ten_frames_decodes_to_ten_frames(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    s = tc.sheet(6, 1)
    renderer = tc.Renderer((160, 120), backend="osmesa")
    with tc.Movie(tmp_path / "spin.mp4", fps=10, renderer=renderer) as movie:
        for k in range(10):
            movie.add(s, camera=tc.Camera().orbit(36 * k))
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "spin.mp4"))
    decoded = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-i", str(tmp_path / "spin.mp4")]
        + ["-f", "rawvideo", "-pix_fmt", "rgba", "-"],
        capture_output=True,
        check=True,
    ).stdout
    assert frames == 10 and len(decoded) == 10 * 160 * 120 * 4
    with tc.Movie(tmp_path / "spin.gif", fps=10, renderer=renderer) as gif:
        for k in range(3):
            gif.add(s, camera=tc.Camera().orbit(120 * k))
    assert (tmp_path / "spin.gif").read_bytes()[:6] == b"GIF89a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spin.gif", "spin.mp4"]


def test_a_failed_movie_leaves_no_file(tmp_path):
    with pytest.raises(ValueError, match="frame 1: 64 x 64"):
        with tc.Movie(tmp_path / "bad.mp4") as movie:
            movie.add(np.zeros((32, 32, 4), np.uint8))
            movie.add(np.zeros((64, 64, 4), np.uint8))
    with pytest.raises(ValueError, match="even sizes"):
        tc.Movie(tmp_path / "odd.mp4").add(np.zeros((33, 32, 4), np.uint8))
    with pytest.raises(ValueError, match=".mp4 or a .gif"):
        tc.Movie(tmp_path / "x.avi")
    assert list(tmp_path.iterdir()) == []


def test_no_ffmpeg_is_a_clear_error(monkeypatch, tmp_path):
    import imageio_ffmpeg

    def missing() -> str:
        raise RuntimeError("no ffmpeg")

    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", missing)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(tc.RenderError, match="pip install 'topocoll\\[render\\]'"):
        tc.Movie(tmp_path / "m.mp4").add(np.zeros((32, 32, 4), np.uint8))


def test_bad_input(renderer):
    s = tc.sheet(2, 1)
    for size in [(0, 10), (10, -1), (20000, 10)]:
        with pytest.raises(ValueError, match="from 1 to 16384"):
            renderer.render(s, size=size)
    with pytest.raises(ValueError, match="no cells have a field 'nope'"):
        renderer.render(s, "nope")
    with pytest.raises(ValueError, match="the 1-cells have no field 'px'"):
        renderer.render(s, (1, "px"))
    with pytest.raises(ValueError, match="unknown colormap"):
        renderer.render(s, colormap="jet")
    with pytest.raises(ValueError, match="RGB or RGBA"):
        renderer.render(s, background=(300, 0, 0))
    with pytest.raises(ValueError, match="C-contiguous"):
        renderer.render(s, out=np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(ValueError, match="finite"):
        renderer.render(s, camera=tc.Camera(position=(np.nan, 0, 0)))
    with pytest.raises(IndexError):
        renderer.render(s, highlight=[(3, 99)])
    g = tc.grid(3, 1)
    g.field(0, "px")[0] = np.inf
    with pytest.warns(RuntimeWarning, match="non-finite positions"):
        renderer.render(g)
    with pytest.raises(tc.RenderError, match="one back end per process"):
        tc.Renderer(backend="egl")


def test_the_flagship_in_pictures(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from topocoll.pictures import flagship

    written = flagship(tmp_path, size=(320, 180))
    assert set(written) == {"movie", "flat_sheet", "before_surgery", "after_surgery", "token_half_way"}
    for name, path in written.items():
        assert path.exists(), name
    before, after = tc.load_png(written["before_surgery"]), tc.load_png(written["after_surgery"])
    assert before.shape == (180, 320, 4) and not np.array_equal(before, after)
    import imageio_ffmpeg

    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(written["movie"]))
    assert frames > 100


CLI = os.environ.get("TOPOCOLL_CLI", "topocoll")


def test_the_cli_renders_a_saved_state_and_a_series_across_a_topology_change(tmp_path):
    pytest.importorskip("h5py")
    s = tc.sheet(4, 1)
    tc.save(s, tmp_path / "s.h5")
    done = subprocess.run(
        [
            CLI,
            "render",
            str(tmp_path / "s.h5"),
            "--out",
            str(tmp_path / "s.png"),
            "--size",
            "200x100",
            "--view",
            "30,20",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert tc.load_png(tmp_path / "s.png").shape == (100, 200, 4)
    bad = subprocess.run(
        [CLI, "render", str(tmp_path / "s.h5"), "--out", str(tmp_path / "b.png"), "--color-by", "nope"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 1 and "no cells have a field 'nope'" in bad.stderr
    assert not (tmp_path / "b.png").exists()

    # A series whose middle cube dies half way: frames after the change have the new topology.
    s.add_field(3, "dead", "bool")
    s.add_field(3, "age", "float64")[:] = [0.0, 1.0, 2.0, 3.0]
    with tc.TimeSeriesWriter(tmp_path / "run.h5") as series:
        for t in range(3):
            series.write(s, float(t))
        s.field(3, "dead")[1] = True
        tc.rules.models.death(3, "dead").apply(s)
        for t in range(3, 6):
            series.write(s, float(t))
    assert s.counts[3] == 3
    from topocoll.pictures import series_frames

    counts = [c.counts[3] for _, c in series_frames(tmp_path / "run.xdmf")]
    assert counts == [4, 4, 4, 3, 3, 3]
    made = subprocess.run(
        [CLI, "movie", str(tmp_path / "run.xdmf"), "--out", str(tmp_path / "run.mp4"), "--size", "160x120"]
        + ["--color-by", "age"],
        capture_output=True,
        text=True,
        env={**os.environ, "TOPOCOLL_PYTHON": sys.executable},  # this test's Python and topocoll
    )
    assert made.returncode == 0, made.stderr
    assert "6 frames" in made.stdout


def test_no_osmesa_and_no_egl_is_a_clear_error_naming_what_to_install():
    """The libraries are opened at run time: where neither opens, topocoll still
    imports, and rendering says what to install (simulated by pointing both back ends
    at libraries that do not exist)."""
    code = "import topocoll as tc\ntry:\n    tc.Renderer()\nexcept tc.RenderError as e:\n    print(e)\n"
    env = {
        **os.environ,
        "TOPOCOLL_OSMESA_LIBRARY": "/nonexistent/libOSMesa.so",
        "TOPOCOLL_EGL_LIBRARY": "/nonexistent/libEGL.so",
    }
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert "no off-screen GL" in done.stdout
    assert "apt-get install libosmesa6" in done.stdout and "apt-get install libegl1 libegl-mesa0" in done.stdout
    assert "/nonexistent/libOSMesa.so ($TOPOCOLL_OSMESA_LIBRARY)" in done.stdout
