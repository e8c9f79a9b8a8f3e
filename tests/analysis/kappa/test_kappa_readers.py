"""Readers: LAMMPS dumps written by LAMMPS itself, hand-made dumps, the package's .npz."""

import gzip
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from screening.analysis import kappa as K
from screening.errors import ParameterError

LMP = shutil.which("lmp") or str(Path(sys.executable).with_name("lmp"))

# A 10 x 8 square lattice (spacing 1.05 in LJ units of lattice 1.0), displaced by two
# ramps: dx = 0.05 x, dy = -0.025 y.  LAMMPS writes the dumps.
LAMMPS_INPUT = """units lj
dimension 2
atom_style atomic
boundary f f p
lattice sq 1.0
region box block 0 10 0 8 -0.5 0.5
create_box 1 box
create_atoms 1 box
mass 1 1.0
compute MyDisp all displace/atom
dump before all custom 1 before.dump id type x y z
run 0
undump before
displace_atoms all ramp x 0.0 0.5 x 0 10 units box
displace_atoms all ramp y 0.0 -0.2 y 0 8 units box
dump after all custom 1 after.dump id type x y z c_MyDisp[1] c_MyDisp[2] c_MyDisp[3] c_MyDisp[4]
run 0
"""


@pytest.fixture(scope="module")
def lammps_dumps(tmp_path_factory):
    if not Path(LMP).exists():
        pytest.skip("no lmp executable")
    d = tmp_path_factory.mktemp("lmp")
    (d / "in.test").write_text(LAMMPS_INPUT)
    subprocess.run([LMP, "-in", "in.test", "-log", "none", "-echo", "none"], cwd=d, check=True,
                   capture_output=True, timeout=120)
    return d / "before.dump", d / "after.dump"


def ramp_truth(x):
    return np.column_stack([0.05 * x[:, 0], -0.025 * x[:, 1]])


def test_lammps_displace_atom_dump(lammps_dumps):
    data = K.read_lammps_dump(lammps_dumps[1])
    assert data.positions.shape == (80, 2) and data.notes["displacement_columns"] == "c_MyDisp"
    # reference positions: a square lattice of spacing 1 (lattice sq 1.0 in 2D LJ units)
    np.testing.assert_allclose(np.sort(np.unique(np.round(data.positions[:, 0], 9))),
                               np.arange(10), atol=1e-9)
    np.testing.assert_allclose(data.displacements, ramp_truth(data.positions), atol=1e-12)


def test_lammps_dump_pair_matched_by_id(lammps_dumps, tmp_path):
    before, after = lammps_dumps
    # shuffle the atom lines of "after": matching must be by id, not by line
    lines = after.read_text().splitlines()
    head, body = lines[:9], lines[9:]
    rng = np.random.default_rng(0)
    (tmp_path / "after.dump").write_text("\n".join(head + [body[i] for i in
                                                           rng.permutation(len(body))]) + "\n")
    data = K.read_dump_pair(before, tmp_path / "after.dump")
    assert np.all(np.diff(data.ids) > 0)
    np.testing.assert_allclose(data.displacements, ramp_truth(data.positions), atol=1e-12)
    single = K.read_lammps_dump(after)
    order = np.argsort(single.ids)
    np.testing.assert_allclose(data.positions, single.positions[order], atol=1e-12)


def write_dump(path, frames, cols, box=((-10, 10), (-10, 10), (-0.5, 0.5))):
    out = []
    for step, rows in frames:
        out += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(rows)),
                "ITEM: BOX BOUNDS ff ff pp"] + [f"{a} {b}" for a, b in box]
        out += ["ITEM: ATOMS " + " ".join(cols)] + [" ".join(f"{v:.17g}" for v in r) for r in rows]
    text = "\n".join(out) + "\n"
    if str(path).endswith(".gz"):
        with gzip.open(path, "wt") as f:
            f.write(text)
    else:
        Path(path).write_text(text)
    return path


def frame(rng, n, shift=0.0):
    ids = rng.permutation(n) + 1
    x = rng.uniform(-9, 9, (n, 2))
    d = rng.normal(size=(n, 2)) * 0.1 + shift
    r = rng.choice([0.45, 0.65], n)
    return ids, x, d, r


@pytest.mark.parametrize("name", ["run.dump", "run.dump.gz"])
def test_dump_frames_radius_and_gzip(tmp_path, name):
    rng = np.random.default_rng(1)
    cols = ["id", "type", "x", "y", "z", "radius", "c_d[1]", "c_d[2]", "c_d[3]", "c_d[4]"]
    frames = []
    for step, shift in ((0, 0.0), (100, 0.3)):
        ids, x, d, r = frame(rng, 50, shift)
        frames.append((step, np.column_stack([ids, np.ones(50), x + d, np.zeros(50), r, d,
                                              np.zeros(50), np.hypot(d[:, 0], d[:, 1])])))
    path = write_dump(tmp_path / name, frames, cols)
    last = K.read_lammps_dump(path)
    assert last.notes["timestep"] == 100
    np.testing.assert_allclose(last.displacements, frames[1][1][:, 6:8], atol=1e-15)
    np.testing.assert_allclose(last.positions, frames[1][1][:, 2:4] - frames[1][1][:, 6:8],
                               atol=1e-14)
    np.testing.assert_array_equal(last.radius, frames[1][1][:, 5])
    assert K.read_lammps_dump(path, frame=0).notes["timestep"] == 0


def test_dump_scaled_coordinates(tmp_path):
    rng = np.random.default_rng(2)
    ids, x, d, _ = frame(rng, 20)
    box = ((-10, 30), (5, 25), (-0.5, 0.5))
    xs = (x + d - np.array([-10, 5])) / np.array([40, 20])
    path = write_dump(tmp_path / "s.dump", [(0, np.column_stack([ids, xs, d]))],
                      ["id", "xs", "ys", "c_u[1]", "c_u[2]"], box)
    np.testing.assert_allclose(K.read_lammps_dump(path).positions, x, atol=1e-12)


@pytest.mark.parametrize("cols,kw,name,needle", [
    (["id", "x", "y"], {}, "FILE", "no displacement columns"),
    (["id", "x", "y", "c_a[1]", "c_a[2]", "f_b[1]", "f_b[2]"], {}, "displacement", "several"),
    (["id", "x", "y", "c_a[1]", "c_a[2]"], {"displacement": "c_z"}, "displacement", "c_z"),
    (["id", "q", "r", "c_a[1]", "c_a[2]"], {}, "FILE", "position columns"),
    (["id", "x", "y", "c_a[1]", "c_a[2]"], {"frame": 3}, "frame", "1 frames"),
])
def test_dump_errors(tmp_path, cols, kw, name, needle):
    rows = np.arange(3 * len(cols), dtype=float).reshape(3, len(cols))
    path = write_dump(tmp_path / "e.dump", [(0, rows)], cols)
    with pytest.raises(ParameterError, match=needle) as info:
        K.read_lammps_dump(path, **kw)
    assert info.value.name == name


def test_not_a_dump_and_truncated(tmp_path):
    (tmp_path / "x.txt").write_text("hello\n")
    with pytest.raises(ParameterError, match="not a LAMMPS text dump"):
        K.read_lammps_dump(tmp_path / "x.txt")
    path = write_dump(tmp_path / "t.dump", [(0, np.zeros((4, 4)))], ["id", "x", "y", "c_a[1]"])
    lines = path.read_text().splitlines()[:-2]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ParameterError, match="truncated"):
        K.read_lammps_dump(path)


def test_pair_with_different_atoms_is_refused(tmp_path):
    cols = ["id", "x", "y"]
    a = write_dump(tmp_path / "a.dump", [(0, np.array([[1, 0, 0], [2, 1, 1], [3, 2, 2.0]]))], cols)
    b = write_dump(tmp_path / "b.dump", [(0, np.array([[1, 0, 0], [2, 1, 1], [4, 2, 2.0]]))], cols)
    with pytest.raises(ParameterError, match="different atoms") as info:
        K.read_dump_pair(a, b)
    assert info.value.name == "FILE2"


def packing_npz(path, rattler_at=None):
    """A hexagonal patch of touching-and-overlapping disks of radius 0.5 (spacing 0.98)
    around a central disk, inside a wall; optionally one disk taken out of contact."""
    pts = []
    for i in range(-12, 13):
        for j in range(-12, 13):
            p = 0.98 * np.array([i + 0.5 * j, j * np.sqrt(3) / 2])
            if 2.6 < np.hypot(*p) < 9.4:
                pts.append(p)
    x = np.array(pts)
    radius = np.full(len(x), 0.5)
    if rattler_at is not None:
        radius[rattler_at] = 0.2  # too small to touch anyone
    np.savez(path, x_before=x, x_after=x * 1.001, radius=radius, r_c=2.0, r_c_after=2.5,
             d0=0.5, r_out=10.0, ids=np.arange(len(x)) + 1)
    return x


def test_inflation_npz_masks_rattlers(tmp_path):
    x = packing_npz(tmp_path / "a.npz")
    data = K.read_inflation(tmp_path / "a.npz")
    assert data.r_in == pytest.approx(2.5) and data.r_out == pytest.approx(9.5)
    assert data.centre == (0.0, 0.0) and data.d0 == 0.5
    np.testing.assert_allclose(data.displacements, 0.001 * x)
    assert data.notes["rattlers"] == 0 and data.mask.all()
    k = len(x) // 2
    packing_npz(tmp_path / "b.npz", rattler_at=k)
    data = K.read_inflation(tmp_path / "b.npz")
    assert data.notes["rattlers"] >= 1 and not data.mask[k]
    kept = K.read_inflation(tmp_path / "b.npz", exclude_rattlers=False)
    assert kept.mask is None and kept.notes["rattlers"] is None


def test_npz_with_d_and_given_radii(tmp_path):
    x = np.random.default_rng(0).normal(size=(10, 2))
    np.savez(tmp_path / "s.npz", x_before=x, d=0.1 * x, r_in=1.0, r_out=5.0, d0=0.2)
    data = K.read(tmp_path / "s.npz")
    np.testing.assert_allclose(data.displacements, 0.1 * x)
    assert (data.r_in, data.r_out, data.d0, data.mask) == (1.0, 5.0, 0.2, None)
    assert K.read(tmp_path / "s.npz", r_out=4.0).r_out == 4.0


def test_read_dispatch_and_errors(tmp_path, lammps_dumps):
    assert K.read(lammps_dumps[1]).notes["displacement_columns"] == "c_MyDisp"
    assert K.read(*lammps_dumps).notes["timesteps"] == [0, 0]
    with pytest.raises(ParameterError, match="no such"):
        K.read(tmp_path / "missing.dump")
    np.savez(tmp_path / "bad.npz", x_before=np.zeros((3, 2)))
    with pytest.raises(ParameterError, match="x_before and x_after"):
        K.read_inflation(tmp_path / "bad.npz")


def test_particle_data_from_a_dict():
    x = np.ones((4, 2))
    p = K.particle_data({"x_before": x, "x_after": 2 * x, "r_in": 1, "r_out": 3, "d0": 0.5})
    np.testing.assert_array_equal(p.displacements, x)
    assert p.centre == (0.0, 0.0) and p.r_out == 3.0
    assert K.particle_data(p) is p
