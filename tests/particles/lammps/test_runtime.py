"""Starting LAMMPS, and which process is MPI rank 0."""

from screening.particles.lammps.runtime import is_root


def test_is_root_follows_the_mpich_rank(monkeypatch):
    monkeypatch.delenv("PMI_RANK", raising=False)
    assert is_root()  # serial: no launcher
    monkeypatch.setenv("PMI_RANK", "0")
    assert is_root()
    monkeypatch.setenv("PMI_RANK", "1")
    assert not is_root()  # read on every call: never cached
    monkeypatch.setenv("PMI_RANK", "12")
    assert not is_root()


def test_pack_command_is_quiet_off_root(monkeypatch):
    import sys

    from screening.cli.commands import pack as cmd

    monkeypatch.setenv("PMI_RANK", "0")
    assert cmd._quiet_if_not_mpi_root() is False
    monkeypatch.setattr(sys, "stdout", sys.stdout)  # restored after the test
    monkeypatch.setenv("PMI_RANK", "1")
    assert cmd._quiet_if_not_mpi_root() is True
    sys.stdout.close()
