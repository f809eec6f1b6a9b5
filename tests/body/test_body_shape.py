"""Shape loading, mesh checks and mass properties (reference cases and invariants)."""

import numpy as np
import pytest

from ejecta.body import Body, Shape
from ejecta.constants import BENNU
from ejecta.shape import MeshError, check_mesh, mass_properties, read_obj, synthetic_top_shape

# A unit cube, outward CCW faces.
CUBE_V = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=float,
)
CUBE_F = np.array(
    [
        [0, 2, 1],
        [0, 3, 2],  # bottom (z=0), normal -z
        [4, 5, 6],
        [4, 6, 7],  # top, +z
        [0, 1, 5],
        [0, 5, 4],  # y=0, -y
        [2, 3, 7],
        [2, 7, 6],  # y=1, +y
        [1, 2, 6],
        [1, 6, 5],  # x=1, +x
        [0, 4, 7],
        [0, 7, 3],  # x=0, -x
    ]
)


def _write_obj(path, v, f, extra=""):
    lines = [f"v {x} {y} {z}" for x, y, z in v] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
    path.write_text("# test\n" + extra + "\n".join(lines) + "\n")
    return path


def test_box_mass_properties_match_closed_form():
    a, b, c = 3.0, 2.0, 1.5
    v = CUBE_V * [a, b, c] + [10.0, -4.0, 2.0]
    vol, com, s2 = mass_properties(v, CUBE_F)
    assert vol == pytest.approx(a * b * c, rel=1e-14)
    np.testing.assert_allclose(com, [10 + a / 2, -4 + b / 2, 2 + c / 2], rtol=1e-14)
    shape = Shape(v, CUBE_F, density=2.0)
    m = 2.0 * a * b * c
    expected = m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(shape.inertia, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(shape.com_offset, com)
    np.testing.assert_allclose(shape.center_of_mass, 0.0, atol=1e-12)


def test_obj_units_and_unused_vertices_dropped(tmp_path):
    v = np.vstack([CUBE_V, [[5.0, 5.0, 5.0]]])  # one unused vertex
    p = _write_obj(tmp_path / "cube.obj", v, CUBE_F, extra="vn 0 0 1\ng cube\n")
    s_km = Shape.from_obj(p, units="km", density=1000.0)
    s_m = Shape.from_obj(p, units="m", density=1000.0)
    assert s_km.n_vertices == 8
    assert s_km.volume == pytest.approx(1e9, rel=1e-12)
    assert s_m.volume == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError, match="units"):
        Shape.from_obj(p, units="au", density=1000.0)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda v, f: (v, f[1:]), "open"),
        (lambda v, f: (v, np.vstack([f[:1, [0, 2, 1]], f[1:]])), "orientation"),
        (lambda v, f: (v, f[:, [0, 2, 1]]), "inside out"),
        (lambda v, f: (v, np.vstack([f, [[0, 0, 1]]])), "degenerate"),
        (lambda v, f: (v, np.vstack([f, f[:2]])), "non-manifold"),
    ],
)
def test_bad_meshes_get_clear_errors(mutate, message):
    v, f = mutate(CUBE_V.copy(), CUBE_F.copy())
    with pytest.raises(MeshError, match=message):
        check_mesh(v, f)


def test_malformed_obj_files(tmp_path):
    p = tmp_path / "bad.obj"
    p.write_text("v 0 0 0\nv 1 0 x\n")
    with pytest.raises(MeshError, match="bad vertex"):
        read_obj(p)
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\n")
    with pytest.raises(MeshError, match="triangular"):
        read_obj(p)
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(MeshError, match="out of range"):
        read_obj(p)
    p.write_text("v 0 0 0\n")
    with pytest.raises(MeshError, match="no faces"):
        read_obj(p)
    with pytest.raises(FileNotFoundError):
        read_obj(tmp_path / "missing.obj")
    _write_obj(p, CUBE_V, CUBE_F[1:])
    with pytest.raises(MeshError, match="open"):
        Shape.from_obj(p, units="m", density=1.0)


def test_synthetic_default_matches_published_dimensions_and_volume():
    # Barnouin et al. 2019: 565 x 535 x 508 m, 0.0615 km^3.
    body = Body.default("bennu")
    s = body.shape
    np.testing.assert_allclose(s.extents, BENNU.dimensions, rtol=1e-12)
    assert s.volume == pytest.approx(BENNU.volume, rel=1e-9)
    assert 1000 <= s.n_faces <= 3000
    np.testing.assert_allclose(s.center_of_mass, 0.0, atol=1e-9)
    check_mesh(s.vertices, s.faces)
    # Principal axes along x, y, z with the largest moment about the spin axis.
    inertia = s.inertia
    assert np.all(np.abs(inertia - np.diag(np.diag(inertia))) < 1e-9 * inertia.max())
    assert inertia[0, 0] < inertia[1, 1] < inertia[2, 2]
    assert body.mu == pytest.approx(BENNU.gm, rel=3e-3)
    assert Body.default("bennu") is body  # cached


def test_synthetic_shape_rejects_impossible_volume():
    with pytest.raises(ValueError, match="volume"):
        synthetic_top_shape((565.0, 535.0, 508.0), 0.2e9, 1190.0)


def test_v20_volume_and_center_of_mass(v20_obj_path):
    # REFERENCES.md section 1: 0.061652 km^3, CoM offset (1.51, -0.46, -0.01) m; 388 unused v.
    s = Shape.from_obj(v20_obj_path, units="km", density=1190.0)
    assert s.n_faces == 12288
    raw_v, _ = read_obj(v20_obj_path)
    assert len(raw_v) - s.n_vertices == 388
    assert s.volume / 1e9 == pytest.approx(0.061652, abs=1e-6)
    np.testing.assert_allclose(s.com_offset, [1.51, -0.46, -0.01], atol=0.006)
    assert 250.0 < s.max_radius < 300.0 and 150.0 < s.min_radius < 250.0


def test_radar_shape_loads(radar_obj_path):
    s = Shape.from_obj(radar_obj_path, units="km", density=1190.0)
    assert s.n_faces == 2692
    assert s.volume / 1e9 == pytest.approx(0.0623, rel=0.03)
