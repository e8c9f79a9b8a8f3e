"""The example script runs and its number is physical."""

import importlib.util
from pathlib import Path


def test_pack_and_inflate_example(tmp_path):
    path = Path(__file__).resolve().parents[2] / "examples" / "pack_and_inflate.py"
    spec = importlib.util.spec_from_file_location("pack_and_inflate", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ratio = mod.main(str(tmp_path / "run"), n=300)
    assert 0.8 < ratio < 1.01


def test_pressure_controlled_example(tmp_path):
    path = Path(__file__).resolve().parents[2] / "examples" / "pack_pressure_controlled.py"
    spec = importlib.util.spec_from_file_location("pack_pressure_controlled", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ratio, fmax = mod.main(str(tmp_path), n=300)
    assert abs(ratio - 1) < 0.01 and fmax < 1e-6


def test_preconditioned_example(tmp_path):
    path = Path(__file__).resolve().parents[2] / "examples" / "pack_preconditioned.py"
    spec = importlib.util.spec_from_file_location("pack_preconditioned", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ratio, fmax = mod.main(str(tmp_path), n=300)
    assert abs(ratio - 1) < 0.01 and fmax < 1e-6
    assert (tmp_path / "jacobi" / "packing.npz").exists()


def test_distributed_source_example(tmp_path):
    path = Path(__file__).resolve().parents[2] / "examples" / "distributed_source.py"
    spec = importlib.util.spec_from_file_location("distributed_source", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # the elastic eigenstrain answer's amplitude: 2K/(K + mu) <= 2, a little more where the
    # packing rearranges (2.08-2.30 at N = 2000); a source applied twice or not at all
    # would give ~4 or 0
    assert 1.8 < mod.main(str(tmp_path / "run")) < 2.6


def test_newton_finish_example(tmp_path):
    path = Path(__file__).resolve().parents[2] / "examples" / "inflate_newton_finish.py"
    spec = importlib.util.spec_from_file_location("inflate_newton_finish", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # both end states balanced to 1e-6 in one basin: FIRE's last three decades of force
    # move the disks by ~1e-3 of the displacement, the two ends agree far below that
    assert mod.main(str(tmp_path), n=300, pressure=2.0) < 1e-5


def test_group_fast_example(tmp_path):
    path = Path(__file__).resolve().parents[2] / "examples" / "pack_group_fast.py"
    spec = importlib.util.spec_from_file_location("pack_group_fast", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ratio, fmax = mod.main(str(tmp_path))
    assert abs(ratio - 1) <= 0.01 and fmax < 1e-6
