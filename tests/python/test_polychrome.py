# The Python module against the CLI and against shapes with known answers.
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import polychrome

CGAL_DATA = pathlib.Path("/usr/share/doc/libcgal-dev/data.tar.gz")


def strip(nx=41, ny=5, length=4.0, width=0.4):
    """A flat strip [0, length] x [0, width], split into right triangles."""
    xs, ys = np.linspace(0, length, nx), np.linspace(0, width, ny)
    V = np.array([[x, y, 0.0] for y in ys for x in xs])
    F = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
            F += [[a, b, c], [a, c, d]]
    return V, np.array(F, dtype=np.int32)


def end_strokes(V):
    """A red stroke on the column x = 0 and a blue one on the last column."""
    x = V[:, 0]
    left, right = np.flatnonzero(x == x.min()), np.flatnonzero(x == x.max())
    return {
        "format": "polychrome-scribbles",
        "version": 1,
        "strokes": [
            {"color": "#ff0000", "points": [{"vertex": int(v)} for v in left]},
            {"color": "#0000ff", "points": [{"vertex": int(v)} for v in right]},
        ],
    }


@pytest.mark.parametrize("method", ["basic", "full"])
def test_strip_with_a_stroke_at_each_end_splits_in_the_middle(method):
    # Flat: every similarity is 1, so the propagation is harmonic along the strip; left and
    # right edges of every vertex weigh alike, so P(red) = 1 - x / length exactly.
    V, F = strip()
    colors, vl, fl = polychrome.colorize(V, F, end_strokes(V), method=method)
    assert colors.dtype == np.uint8 and colors.shape == (len(V), 3)
    assert vl.dtype == np.int32 and vl.shape == (len(V),)
    assert fl.dtype == np.int32 and fl.shape == (len(F),)
    x = V[:, 0] / V[:, 0].max()
    assert np.all(vl[x < 0.49] == 0) and np.all(vl[x > 0.51] == 1)
    centroid_x = x[F].mean(axis=1)
    assert np.all(fl[centroid_x < 0.49] == 0) and np.all(fl[centroid_x > 0.51] == 1)
    # Colors mix red and blue by the ramp: red channel 255 (1 - x), green 0.
    assert np.all(np.abs(colors[:, 0].astype(float) - 255 * (1 - x)) <= 1.0)
    assert np.all(colors[:, 1] == 0)


def test_session_add_stroke_and_undo():
    V, F = strip()
    s = polychrome.Session(V, F)
    assert np.all(s.vertex_labels == -1) and s.probabilities.shape == (len(V), 0)
    scribbles = end_strokes(V)
    s.set_scribbles(scribbles)
    two = s.vertex_labels
    p = s.probabilities
    assert p.shape == (len(V), 2)
    assert np.allclose(p.sum(axis=1), 1.0)
    assert np.allclose(p[:, 0], 1 - V[:, 0] / V[:, 0].max(), atol=1e-6)
    # Views, not copies: two reads share memory, and are read-only.
    assert np.shares_memory(s.vertex_labels, s.vertex_labels)
    with pytest.raises(ValueError):
        two[0] = 5
    # A green stroke in the middle column takes the middle of the strip.
    x = V[:, 0]
    mid = np.flatnonzero(np.isclose(x, x.max() / 2))
    s.add_stroke("#00ff00", V[mid])
    assert s.num_strokes == 3 and s.label_colors == ["#ff0000", "#0000ff", "#00ff00"]
    assert np.all(s.vertex_labels[mid] == 2)
    xn = x / x.max()
    assert np.all(s.vertex_labels[(xn > 0.4) & (xn < 0.6)] == 2)
    assert np.all(s.vertex_labels[xn < 0.2] == 0) and np.all(s.vertex_labels[xn > 0.8] == 1)
    # The view taken before the stroke still holds the earlier result.
    assert np.all(two[(xn > 0.4) & (xn < 0.49)] == 0)
    s.undo()
    assert s.num_strokes == 2
    assert np.array_equal(s.vertex_labels, two)
    s.undo()
    assert np.all(s.vertex_labels == -1)
    with pytest.raises(ValueError, match="nothing to undo"):
        s.undo()


def test_read_and_write_mesh_round_trip(tmp_path):
    V, F = strip(6, 3)
    colors = (np.arange(len(V) * 3) % 256).astype(np.uint8).reshape(-1, 3)
    path = tmp_path / "strip.ply"
    polychrome.write_mesh(path, V, F, colors)
    V2, F2 = polychrome.read_mesh(path)
    assert V2.dtype == np.float64 and V2.shape == V.shape and F2.dtype == np.int32
    assert np.allclose(V2, V) and np.array_equal(F2, F)
    assert not V2.flags.owndata  # a view of the mesh the reader built


@pytest.fixture(scope="module")
def demo(cli, tmp_path_factory):
    """The CLI's demo run (the camel from libcgal-demo with the shipped scribbles)."""
    if not CGAL_DATA.exists():
        pytest.skip(f"{CGAL_DATA} is absent (libcgal-demo): no demo mesh")
    d = tmp_path_factory.mktemp("demo")
    env = dict(os.environ, XDG_CACHE_HOME=str(d / "cache"))
    subprocess.run([cli, "colorize", "-q", "--no-cache", "-o", d / "cli.ply", "--vertex-labels", d / "v.txt",
                    "--face-labels", d / "f.txt"], check=True, env=env)
    mesh = d / "cache" / "polychrome" / "demo" / "camel.off"
    scribbles = pathlib.Path(cli).resolve().parent / "demo" / "camel.scribbles.json"
    return d, mesh, scribbles


def test_colorize_gives_the_cli_labels_and_colors_on_a_real_mesh(demo, tmp_path):
    d, mesh, scribbles = demo
    V, F = polychrome.read_mesh(mesh)
    colors, vl, fl = polychrome.colorize(V, F, json.loads(scribbles.read_text()))
    assert np.array_equal(vl, np.loadtxt(d / "v.txt", dtype=np.int32))
    assert np.array_equal(fl, np.loadtxt(d / "f.txt", dtype=np.int32))
    assert len(set(vl.tolist())) > 2  # a real split, not one label
    polychrome.write_mesh(tmp_path / "py.ply", V, F, colors)
    assert (tmp_path / "py.ply").read_bytes() == (d / "cli.ply").read_bytes()
    # A path works as well as a dict; so does a session.
    _, vl2, _ = polychrome.colorize(V, F, str(scribbles))
    assert np.array_equal(vl2, vl)
    s = polychrome.Session(V, F)
    s.set_scribbles(scribbles)
    assert np.array_equal(s.vertex_labels, vl)
    # The session's face labels are the CLI's too: after the border cut, which its solves skip
    # and which runs when the face labels are read. The cut changes some faces here: the
    # propagation's own labels (leading mean probability per face) differ from the CLI's.
    uncut = s.probabilities[F].sum(axis=1).argmax(axis=1)
    assert np.count_nonzero(uncut != fl) > 0, "the cut changes nothing on the camel: the test could not tell"
    assert np.array_equal(s.face_labels, fl)
    assert np.shares_memory(s.face_labels, s.face_labels)  # cut once per solve, then views
    # After a change, the next read cuts the new solve, as a fresh colorize() would.
    strokes = json.loads(scribbles.read_text())
    strokes["strokes"] = strokes["strokes"][1:]
    s.set_scribbles(strokes)
    assert np.array_equal(s.face_labels, polychrome.colorize(V, F, strokes)[2])


def cli_error(cli, *args):
    r = subprocess.run([cli, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    line = r.stderr.strip().splitlines()[0]
    assert line.startswith("polychrome: ")
    return line[len("polychrome: "):]


def test_errors_raise_value_error_with_the_cli_message(cli, tmp_path):
    V, F = strip(6, 3)
    mesh = tmp_path / "strip.off"
    polychrome.write_mesh(mesh, V, F)
    bad = end_strokes(V)
    bad["strokes"][1]["color"] = "#12345g"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    expected = cli_error(cli, "colorize", "-q", "--no-cache", mesh, "--scribbles", path, "-o", tmp_path / "o.ply")
    assert "strokes[1].color" in expected
    with pytest.raises(ValueError) as e:
        polychrome.colorize(V, F, path)
    assert str(e.value) == expected
    # Out-of-range vertex ids: the same message naming the stroke and point.
    far = end_strokes(V)
    far["strokes"][0]["points"][1] = {"vertex": 10**6}
    path.write_text(json.dumps(far))
    expected = cli_error(cli, "colorize", "-q", "--no-cache", mesh, "--scribbles", path, "-o", tmp_path / "o.ply")
    with pytest.raises(ValueError) as e:
        polychrome.colorize(V, F, path)
    assert str(e.value) == expected
    # A malformed mesh file.
    broken = tmp_path / "broken.off"
    broken.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    expected = cli_error(cli, "colorize", "-q", "--no-cache", broken, "--scribbles", path, "-o", tmp_path / "o.ply")
    with pytest.raises(ValueError) as e:
        polychrome.read_mesh(broken)
    assert str(e.value) == expected
    # Arrays are checked where they enter.
    with pytest.raises(ValueError, match=r"^F: row 0: vertex index 99 out of range \(18 vertices\)$"):
        polychrome.colorize(V, np.array([[0, 1, 99]]), end_strokes(V))
    with pytest.raises(ValueError, match=r"^V: expected an array of shape \(n, 3\)"):
        polychrome.colorize(V[:, :2], F, end_strokes(V))
    with pytest.raises(ValueError, match="method: expected 'full' or 'basic'"):
        polychrome.colorize(V, F, end_strokes(V), method="fast")
