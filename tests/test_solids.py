import numpy as np
import pytest

from harness.scene.solids import SOLID_NAMES, solid

FACES = {"tetrahedron": 4, "cube": 6, "octahedron": 8, "dodecahedron": 12, "icosahedron": 20}


@pytest.mark.parametrize("name", SOLID_NAMES)
def test_platonic_solid(name):
    s = solid(name)
    assert len(s.faces) == FACES[name]
    edges = {tuple(sorted(e)) for f in s.faces for e in zip(f, f[1:] + f[:1])}
    assert len(s.vertices) - len(edges) + len(s.faces) == 2  # Euler characteristic
    np.testing.assert_allclose(np.linalg.norm(s.vertices, axis=1), 1.0)  # circumradius 1
    np.testing.assert_allclose(s.vertices.mean(axis=0), 0.0, atol=1e-12)  # centred
    # every face regular with the same number of corners
    assert len({len(f) for f in s.faces}) == 1
    tri = s.positions.reshape(-1, 3, 3).astype(np.float64)
    n = s.normals.reshape(-1, 3, 3)
    assert (n == n[:, :1]).all()  # flat per-face normals, non-indexed
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-6)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    cross /= np.linalg.norm(cross, axis=1, keepdims=True)
    np.testing.assert_allclose(cross, n[:, 0], atol=1e-6)  # counter-clockwise seen from outside
    assert ((tri.mean(axis=1) * n[:, 0]).sum(-1) > 0).all()  # outward
    # the planes bound the solid: all corners inside or on every plane
    assert (s.vertices @ s.plane_normals.T <= s.plane_offsets + 1e-9).all()


def test_unknown_solid_names_the_known_ones():
    with pytest.raises(KeyError, match="cube"):
        solid("sphere")
