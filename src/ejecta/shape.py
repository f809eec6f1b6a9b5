"""Closed triangulated shapes: Wavefront OBJ loading, mesh checks, constant-density mass properties,
and a synthetic top-shaped default.

Conventions
-----------
Vertices are in metres in the body-fixed frame ``B``; faces are int64 vertex indices ordered
counter-clockwise seen from outside, so that ``(v1 - v0) x (v2 - v0)`` points outward. A
:class:`Shape` is always *recentred* on its constant-density centre of mass; ``com_offset`` holds
the centre of mass in the coordinates the vertices were given in (``r_file = r_B + com_offset``).

Mass properties use the signed-tetrahedron decomposition about the origin (e.g. Dobrovolskis 1996,
Icarus 124:698, "Inertia of any polyhedron"): each facet with the origin spans a tetrahedron of
signed volume ``det[v0 v1 v2] / 6``; their sums give the volume, first and second moments exactly.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path

import numpy as np

#: OBJ length units accepted by :func:`read_obj` and their size in metres.
UNITS: dict[str, float] = {"m": 1.0, "km": 1000.0}


#: File name of the OSIRIS-REx SPC v20 Bennu shape model (12,288 facets, vertices in km).
V20_OBJ = "g_12580mm_spc_obj_0000n00000_v020_noComments.obj"

#: Where :func:`shared_shape_file` looks when ``$EJECTA_SHARED_DATA`` is unset: the project's
#: ``shared/data/bennu`` folder beside the working directory (``../shared/data/bennu``).
SHARED_DATA_DEFAULT = Path("..") / "shared" / "data" / "bennu"


def shared_shape_file(name: str) -> Path:
    """Path of a shape file in the shared data folder.

    The folder is ``$EJECTA_SHARED_DATA`` when set, else :data:`SHARED_DATA_DEFAULT` (relative
    to the working directory). The package never ships these files.

    Raises
    ------
    FileNotFoundError
        Naming the path looked at and the variable that sets it.
    """
    root = Path(os.environ.get("EJECTA_SHARED_DATA", SHARED_DATA_DEFAULT))
    path = root / name
    if not path.is_file():
        raise FileNotFoundError(
            f"shape file {path} not found; set EJECTA_SHARED_DATA to the folder that holds {name}"
        )
    return path


class MeshError(ValueError):
    """A shape file or mesh is malformed, open, inconsistently oriented or inside out."""


# ----------------------------------------------------------------------------------------------
# OBJ parsing
# ----------------------------------------------------------------------------------------------


def read_obj(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read the vertices and triangular faces of a Wavefront OBJ file, in the file's units.

    Only ``v`` and ``f`` records matter; texture/normal indices (``f 1/2/3``) are ignored, negative
    (relative) indices are resolved, and other records (``vn``, ``vt``, ``g``, ``o``, ``s``,
    comments) are skipped. Polygons with more than three vertices are rejected rather than
    triangulated, because a non-planar polygon has no unique triangulation.

    Parameters
    ----------
    path : str or Path
        The OBJ file.

    Returns
    -------
    vertices : (V, 3) float64 ndarray
        All ``v`` records, unused ones included [file units].
    faces : (F, 3) int64 ndarray
        Zero-based vertex indices.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    MeshError
        On a malformed record (line number given), an index out of range, or no faces.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"OBJ file not found: {path}")
    verts: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    with path.open("r", encoding="utf-8", errors="replace") as fh:
        for lineno, raw in enumerate(fh, start=1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            tok = line.split()
            if tok[0] == "v":
                if len(tok) < 4:
                    raise MeshError(f"{path}:{lineno}: vertex needs 3 coordinates: {raw.strip()!r}")
                try:
                    x, y, z = (float(t) for t in tok[1:4])
                except ValueError:
                    raise MeshError(f"{path}:{lineno}: bad vertex {raw.strip()!r}") from None
                if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
                    raise MeshError(f"{path}:{lineno}: non-finite vertex {raw.strip()!r}")
                verts.append((x, y, z))
            elif tok[0] == "f":
                if len(tok) != 4:
                    raise MeshError(
                        f"{path}:{lineno}: only triangular faces are supported, got "
                        f"{len(tok) - 1} vertices: {raw.strip()!r}"
                    )
                idx = []
                for t in tok[1:]:
                    try:
                        k = int(t.split("/", 1)[0])
                    except ValueError:
                        raise MeshError(f"{path}:{lineno}: bad face {raw.strip()!r}") from None
                    if k == 0:
                        raise MeshError(f"{path}:{lineno}: OBJ indices start at 1, got 0")
                    # Negative indices count back from the vertices read so far (OBJ spec).
                    idx.append(k - 1 if k > 0 else len(verts) + k)
                faces.append((idx[0], idx[1], idx[2]))
    if not faces:
        raise MeshError(f"{path}: no faces found")
    v = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64)
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"{path}: face index out of range (file has {len(v)} vertices)")
    return v, f


def drop_unused_vertices(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Remove vertices that no face references and renumber the faces.

    Returns
    -------
    vertices : (V', 3) ndarray, faces : (F, 3) int64 ndarray
    """
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used), dtype=np.int64)
    return np.ascontiguousarray(vertices[used]), np.ascontiguousarray(remap[faces])


# ----------------------------------------------------------------------------------------------
# Mesh checks
# ----------------------------------------------------------------------------------------------


def mesh_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges of a closed, consistently oriented triangle mesh.

    Returns
    -------
    edges : (E, 2) int64 ndarray
        Vertex indices ``(i, j)`` as traversed by the first face ``fa`` (i -> j CCW in ``fa``).
    edge_faces : (E, 2) int64 ndarray
        ``(fa, fb)``: ``fa`` traverses the edge i -> j, ``fb`` traverses it j -> i.

    Assumes :func:`check_mesh` passed (each directed edge appears exactly once).
    """
    f = np.asarray(faces, dtype=np.int64)
    nf = len(f)
    src = f.reshape(-1)
    dst = f[:, [1, 2, 0]].reshape(-1)
    face_of = np.repeat(np.arange(nf, dtype=np.int64), 3)
    nv = int(f.max()) + 1
    fwd = src < dst
    key_f = src[fwd] * nv + dst[fwd]
    key_b = dst[~fwd] * nv + src[~fwd]
    of = np.argsort(key_f, kind="stable")
    ob = np.argsort(key_b, kind="stable")
    edges = np.stack([src[fwd][of], dst[fwd][of]], axis=1)
    edge_faces = np.stack([face_of[fwd][of], face_of[~fwd][ob]], axis=1)
    return np.ascontiguousarray(edges), np.ascontiguousarray(edge_faces)


def check_mesh(vertices: np.ndarray, faces: np.ndarray, *, name: str = "mesh") -> None:
    """Check that a triangle mesh bounds a solid with outward, consistent orientation.

    Nothing is repaired: a failed check raises with the reason.

    Checks, in order: finite vertices; faces are (F, 3) indices in range; no face repeats a vertex
    or has zero area; the mesh is closed and manifold (every undirected edge belongs to exactly two
    faces); orientation is consistent (each directed edge appears exactly once, so the two faces
    sharing an edge traverse it in opposite directions); the signed volume is positive (outward
    normals).

    Parameters
    ----------
    vertices : (V, 3) ndarray
        Vertex positions (any length unit).
    faces : (F, 3) int ndarray
        Zero-based vertex indices.
    name : str
        Used in error messages.

    Raises
    ------
    MeshError
        Naming the first check that failed and an offending face or edge.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4:
        raise MeshError(f"{name}: vertices must be (V>=4, 3), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise MeshError(f"{name}: vertices contain NaN or infinite values")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) < 4:
        raise MeshError(f"{name}: faces must be (F>=4, 3) triangles, got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise MeshError(f"{name}: faces must be integer indices, got dtype {f.dtype}")
    f = f.astype(np.int64)
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError(f"{name}: face index out of range [0, {len(v) - 1}]")
    bad = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    if np.any(bad):
        raise MeshError(f"{name}: face {int(np.argmax(bad))} repeats a vertex (degenerate)")
    cr = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area2 = np.linalg.norm(cr, axis=1)
    scale = float(np.max(np.ptp(v, axis=0))) ** 2
    tiny = area2 <= 1e-14 * scale
    if np.any(tiny):
        raise MeshError(f"{name}: face {int(np.argmax(tiny))} has zero area (degenerate)")
    nv = len(v)
    src = f.reshape(-1)
    dst = f[:, [1, 2, 0]].reshape(-1)
    directed = src * nv + dst
    uniq_d, cnt_d = np.unique(directed, return_counts=True)
    undirected = np.minimum(src, dst) * nv + np.maximum(src, dst)
    uniq_u, cnt_u = np.unique(undirected, return_counts=True)
    if np.any(cnt_u != 2):
        k = int(np.argmax(cnt_u != 2))
        i, j = divmod(int(uniq_u[k]), nv)
        what = "open (boundary edge)" if cnt_u[k] == 1 else "non-manifold"
        raise MeshError(
            f"{name}: mesh is {what}: edge ({i}, {j}) belongs to {int(cnt_u[k])} face(s); "
            "a closed surface needs exactly 2"
        )
    if np.any(cnt_d != 1):
        k = int(np.argmax(cnt_d != 1))
        i, j = divmod(int(uniq_d[k]), nv)
        raise MeshError(
            f"{name}: inconsistent orientation: directed edge {i}->{j} is traversed by "
            f"{int(cnt_d[k])} faces (neighbouring faces must traverse a shared edge oppositely)"
        )
    vol = float(np.einsum("ij,ij->", v[f[:, 0]], cr)) / 6.0
    if vol <= 0.0:
        raise MeshError(
            f"{name}: mesh is inside out (signed volume {vol:.6g} <= 0): faces must be "
            "counter-clockwise seen from outside"
        )


# ----------------------------------------------------------------------------------------------
# Mass properties
# ----------------------------------------------------------------------------------------------


def mass_properties(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume, centroid and second-moment (covariance) tensor of a closed polyhedron.

    Exact for any closed, outward triangle mesh, by summing signed tetrahedra (origin, v0, v1, v2).
    For a tetrahedron with edge matrix A = [v0 v1 v2] the second moment about the origin is
    ``det(A)/120 * A K A^T`` with ``K = ones + I`` (Tonon 2004, J. Math. Stat. 1:8).

    Returns
    -------
    volume : float [unit^3]
    centroid : (3,) ndarray [unit]
    second_moment : (3, 3) ndarray
        ``integral of (r - c)(r - c)^T dV`` about the centroid c [unit^5].
    """
    v = np.asarray(vertices, dtype=np.float64)
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    vol = det.sum() / 6.0
    centroid = (det[:, None] * (a + b + c)).sum(axis=0) / (24.0 * vol)
    s = a + b + c
    # sum over tets of det/120 * (a a^T + b b^T + c c^T + s s^T)
    m2 = (
        np.einsum("i,ij,ik->jk", det, a, a)
        + np.einsum("i,ij,ik->jk", det, b, b)
        + np.einsum("i,ij,ik->jk", det, c, c)
        + np.einsum("i,ij,ik->jk", det, s, s)
    ) / 120.0
    m2c = m2 - vol * np.outer(centroid, centroid)
    return float(vol), centroid, 0.5 * (m2c + m2c.T)


def _closest_distance_to_triangles(
    p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
) -> np.ndarray:
    """Distance from point p (3,) to each triangle (a, b, c) rows (Ericson 2005, sec. 5.1.5)."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
    q = a + v[:, None] * ab + w[:, None] * ac  # interior region
    # Edge and vertex regions.
    m = (d1 <= 0) & (d2 <= 0)
    q[m] = a[m]
    m = (d3 >= 0) & (d4 <= d3)
    q[m] = b[m]
    m = (d6 >= 0) & (d5 <= d6)
    q[m] = c[m]
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        q[m] = a[m] + t[m, None] * ab[m]
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        q[m] = a[m] + t[m, None] * ac[m]
        m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        q[m] = b[m] + t[m, None] * (c[m] - b[m])
    return np.linalg.norm(q - p, axis=1)


# ----------------------------------------------------------------------------------------------
# Shape
# ----------------------------------------------------------------------------------------------


class Shape:
    """A closed triangulated surface bounding a constant-density solid, in body-fixed metres.

    Construct with :meth:`from_obj`, :meth:`from_arrays` or :func:`synthetic_top_shape`; the
    constructor checks the mesh (:func:`check_mesh`) and recentres it on the centre of mass.

    Parameters
    ----------
    vertices : (V, 3) array_like [m]
        Every vertex must be used by a face (see :func:`drop_unused_vertices`).
    faces : (F, 3) int array_like
        Outward, counter-clockwise triangles.
    density : float
        Bulk density [kg/m^3] used for ``mass`` and ``inertia``.
    recenter : bool
        Shift vertices so the constant-density centre of mass is the origin (default True).
    name : str
        Label used in messages.

    Attributes
    ----------
    vertices : (V, 3) ndarray [m]
    faces : (F, 3) int64 ndarray
    com_offset : (3,) ndarray [m]
        Centre of mass in the input coordinates (zero shift if ``recenter`` is False).
    density : float [kg/m^3]
    """

    def __init__(
        self,
        vertices: np.ndarray,
        faces: np.ndarray,
        density: float,
        *,
        recenter: bool = True,
        name: str = "shape",
    ) -> None:
        v = np.array(vertices, dtype=np.float64)
        f = np.array(faces)
        try:
            rho = float(density)
        except (TypeError, ValueError):
            rho = float("nan")
        if not (math.isfinite(rho) and rho > 0):
            raise ValueError(f"density must be a positive finite number [kg/m^3], got {density!r}")
        check_mesh(v, f, name=name)
        f = f.astype(np.int64)
        if len(np.unique(f)) != len(v):
            raise MeshError(
                f"{name}: {len(v) - len(np.unique(f))} vertices are not used by any face; "
                "drop them first (drop_unused_vertices)"
            )
        vol, com, _ = mass_properties(v, f)
        if recenter:
            v = v - com
            self.com_offset = com
        else:
            self.com_offset = np.zeros(3)
        v.setflags(write=False)
        f.setflags(write=False)
        self.vertices: np.ndarray = v
        self.faces: np.ndarray = f
        self.density = rho
        self.name = name
        self._volume = vol

    # -- constructors -------------------------------------------------------------------------

    @classmethod
    def from_obj(
        cls,
        path: str | Path,
        units: str,
        density: float,
        *,
        recenter: bool = True,
    ) -> Shape:
        """Load an OBJ shape model, dropping unused vertices and checking the mesh.

        Parameters
        ----------
        path : str or Path
            Wavefront OBJ file with triangular faces.
        units : {"km", "m"}
            Length unit of the file's vertices (stated by the caller: OBJ files carry none).
        density : float
            Bulk density [kg/m^3].
        recenter : bool
            Recentre on the constant-density centre of mass (default True).

        Raises
        ------
        ValueError
            If ``units`` is not one of ``UNITS``.
        MeshError
            If the file is malformed or the mesh open, inconsistently oriented or inside out.
        """
        if units not in UNITS:
            raise ValueError(f"units must be one of {sorted(UNITS)}, got {units!r}")
        v, f = read_obj(path)
        v, f = drop_unused_vertices(v, f)
        return cls(v * UNITS[units], f, density, recenter=recenter, name=Path(path).name)

    @classmethod
    def from_arrays(
        cls,
        vertices_m: np.ndarray,
        faces: np.ndarray,
        density: float,
        *,
        recenter: bool = True,
        name: str = "shape",
    ) -> Shape:
        """Build from vertex [m] and face arrays (same checks as the constructor)."""
        return cls(vertices_m, faces, density, recenter=recenter, name=name)

    # -- geometry ------------------------------------------------------------------------------

    @property
    def n_vertices(self) -> int:
        """Number of vertices."""
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        """Number of triangular facets."""
        return len(self.faces)

    @cached_property
    def _cross(self) -> np.ndarray:
        v, f = self.vertices, self.faces
        return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])

    @cached_property
    def facet_normals(self) -> np.ndarray:
        """Outward unit normals (F, 3)."""
        c = self._cross
        return c / np.linalg.norm(c, axis=1)[:, None]

    @cached_property
    def facet_areas(self) -> np.ndarray:
        """Facet areas (F,) [m^2]."""
        return 0.5 * np.linalg.norm(self._cross, axis=1)

    @cached_property
    def facet_centers(self) -> np.ndarray:
        """Facet centroids (F, 3) [m]."""
        return self.vertices[self.faces].mean(axis=1)

    @cached_property
    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """``(edges (E, 2), edge_faces (E, 2))``, see :func:`mesh_edges`."""
        return mesh_edges(self.faces)

    @property
    def volume(self) -> float:
        """Enclosed volume [m^3]."""
        return self._volume

    @property
    def mass(self) -> float:
        """density * volume [kg]."""
        return self.density * self._volume

    @cached_property
    def center_of_mass(self) -> np.ndarray:
        """Constant-density centre of mass in the current (body-fixed) coordinates [m].

        Zero to rounding after recentring; the shift applied is ``com_offset``.
        """
        return mass_properties(self.vertices, self.faces)[1]

    @cached_property
    def second_moment(self) -> np.ndarray:
        """integral of (r - c)(r - c)^T dV about the centre of mass (3, 3) [m^5]."""
        return mass_properties(self.vertices, self.faces)[2]

    @cached_property
    def inertia(self) -> np.ndarray:
        """Inertia tensor about the centre of mass for constant density (3, 3) [kg m^2].

        ``I = rho (tr(S) 1 - S)`` with ``S`` the :attr:`second_moment`.
        """
        s = self.second_moment
        return self.density * (np.trace(s) * np.eye(3) - s)

    @cached_property
    def principal_moments(self) -> np.ndarray:
        """Eigenvalues of :attr:`inertia`, ascending [kg m^2]."""
        return np.linalg.eigvalsh(self.inertia)

    @cached_property
    def max_radius(self) -> float:
        """Radius of the Brillouin sphere: largest vertex distance from the origin [m]."""
        return float(np.max(np.linalg.norm(self.vertices, axis=1)))

    @cached_property
    def min_radius(self) -> float:
        """Smallest distance from the origin to the surface [m]."""
        v, f = self.vertices, self.faces
        d = _closest_distance_to_triangles(np.zeros(3), v[f[:, 0]], v[f[:, 1]], v[f[:, 2]])
        return float(np.min(d))

    @cached_property
    def radius_vol_eq(self) -> float:
        """Radius of the sphere of equal volume [m]."""
        return (3.0 * self._volume / (4.0 * math.pi)) ** (1.0 / 3.0)

    @cached_property
    def extents(self) -> np.ndarray:
        """Axis-aligned extents (x, y, z) [m]."""
        return np.ptp(self.vertices, axis=0)

    def mesh_hash(self) -> str:
        """SHA-256 of vertices and faces (used as a cache key)."""
        import hashlib

        h = hashlib.sha256()
        h.update(np.ascontiguousarray(self.vertices).tobytes())
        h.update(np.ascontiguousarray(self.faces).tobytes())
        return h.hexdigest()

    def __repr__(self) -> str:
        return (
            f"Shape({self.name!r}, {self.n_faces} facets, volume {self.volume / 1e9:.6f} km^3, "
            f"extents {np.round(self.extents, 1).tolist()} m)"
        )


# ----------------------------------------------------------------------------------------------
# Synthetic default shape
# ----------------------------------------------------------------------------------------------


def _octasphere(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors and outward faces of an octahedron whose faces are split n x n, projected.

    The octahedron's vertices lie on the axes and its edges on the coordinate planes, so the
    equator, the poles and the 0/90/180/270 deg meridians are vertices/edges of the mesh.
    """
    verts: list[np.ndarray] = []
    faces: list[tuple[int, int, int]] = []
    index: dict[tuple[int, int, int], int] = {}

    def vid(p: np.ndarray) -> int:
        # Quantised key merges the vertices shared by neighbouring octants.
        key = tuple(int(round(x * 4 * n)) for x in p)
        if key not in index:
            index[key] = len(verts)
            verts.append(p)
        return index[key]

    for sx in (1.0, -1.0):
        for sy in (1.0, -1.0):
            for sz in (1.0, -1.0):
                ex, ey, ez = np.array([sx, 0, 0]), np.array([0, sy, 0]), np.array([0, 0, sz])
                # Keep CCW seen from outside: flip when the octant is left-handed.
                flip = sx * sy * sz < 0
                grid: dict[tuple[int, int], int] = {}
                for i in range(n + 1):
                    for j in range(n + 1 - i):
                        k = n - i - j
                        p = (i * ex + j * ey + k * ez) / n
                        grid[(i, j)] = vid(p)
                for i in range(n):
                    for j in range(n - i):
                        a, b, c = grid[(i, j)], grid[(i + 1, j)], grid[(i, j + 1)]
                        faces.append((a, c, b) if flip else (a, b, c))
                        if i + j < n - 1:
                            a, b, c = grid[(i + 1, j)], grid[(i + 1, j + 1)], grid[(i, j + 1)]
                            faces.append((a, c, b) if flip else (a, b, c))
    u = np.array(verts, dtype=np.float64)
    u /= np.linalg.norm(u, axis=1)[:, None]
    f = np.array(faces, dtype=np.int64)
    # Octant (+,+,+) listed as (x, y, z) gives CCW from outside: verify and fix globally once.
    cr = np.cross(u[f[:, 1]] - u[f[:, 0]], u[f[:, 2]] - u[f[:, 0]])
    if np.einsum("ij,ij->", cr, u[f[:, 0]]) < 0:
        f = f[:, [0, 2, 1]]
    return u, f


def _top_radius(u: np.ndarray, semi_axes: Sequence[float], p: float) -> np.ndarray:
    """Distance along unit directions u to the surface ((rho_e)^p + |z/c|^p = 1).

    ``rho_e = sqrt((x/a)^2 + (y/b)^2)``: an elliptic equatorial ridge with a super-elliptic
    meridian; p = 2 is the ellipsoid, p -> 1 a double cone. For p >= 1 the solid is convex.
    """
    a, b, c = semi_axes
    rho = np.sqrt((u[:, 0] / a) ** 2 + (u[:, 1] / b) ** 2)
    return 1.0 / (rho**p + np.abs(u[:, 2] / c) ** p) ** (1.0 / p)


def synthetic_top_shape(
    dimensions: Sequence[float],
    volume: float,
    density: float,
    *,
    subdivisions: int = 16,
    name: str = "synthetic_top",
) -> Shape:
    """A synthetic top-shaped ("spinning-top") polyhedron with given extents and volume.

    The surface is ``(sqrt((x/a)^2 + (y/b)^2))^p + |z/c|^p = 1`` with semi-axes
    ``(a, b, c) = dimensions / 2``: an elliptic equatorial ridge and a super-elliptic meridian
    between an ellipsoid (p = 2) and a double cone (p = 1). It is sampled radially on a subdivided
    octahedron (vertices on the axes, so the extents are exact) and the exponent ``p`` is solved so
    that the *polyhedron's* volume equals ``volume``. This is generated in code from the two
    published numbers only; it is not derived from any shape file. For Bennu (565 x 535 x 508 m,
    0.0615 km^3, Barnouin et al. 2019) p is about 1.43.

    Parameters
    ----------
    dimensions : (3,) float
        Extents along x, y, z [m] (z is the spin axis; the shortest is expected there).
    volume : float
        Target volume [m^3]; must lie between the double cone (2/3 pi a b c) and the ellipsoid.
    density : float
        Bulk density [kg/m^3].
    subdivisions : int
        Octahedron edge subdivisions n; the mesh has 8 n^2 facets (default 16: 2048 facets).

    Raises
    ------
    ValueError
        If the volume cannot be matched with 1 <= p <= 2 or the inputs are not positive.
    """
    from scipy.optimize import brentq

    dims = np.asarray(dimensions, dtype=np.float64)
    if dims.shape != (3,) or not np.all(dims > 0):
        raise ValueError(f"dimensions must be three positive extents [m], got {dimensions!r}")
    if not (isinstance(subdivisions, int) and 2 <= subdivisions <= 128):
        raise ValueError(f"subdivisions must be an int in [2, 128], got {subdivisions!r}")
    semi = dims / 2.0
    u, f = _octasphere(subdivisions)

    def poly_volume(p: float) -> float:
        v = u * _top_radius(u, semi, p)[:, None]
        return mass_properties(v, f)[0]

    lo, hi = poly_volume(1.0), poly_volume(2.0)
    if not (lo < volume < hi):
        raise ValueError(
            f"volume {volume:.6g} m^3 cannot be matched by a top shape with these dimensions: "
            f"allowed range ({lo:.6g}, {hi:.6g}) m^3 at {subdivisions} subdivisions"
        )
    p = brentq(lambda q: poly_volume(q) - volume, 1.0, 2.0, xtol=1e-13, rtol=1e-14)
    v = u * _top_radius(u, semi, p)[:, None]
    shape = Shape(v, f, density, recenter=True, name=name)
    shape.meridian_exponent = float(p)  # type: ignore[attr-defined]
    return shape
