"""The run tally (cost of a run, resumed calls included)."""

from screening.particles.tally import RunTally


def test_add_accumulates():
    t = RunTally(10, 5, 1.5)
    t.add(3, 2)
    t.add(1, 1)
    assert (t.evaluations, t.iterations, t.wall_s) == (14, 8, 1.5)


def test_set_since_counts_from_a_base_not_from_itself():
    t = RunTally(10, 5)
    base = RunTally(t.evaluations, t.iterations)
    for evals, iters in ((4, 2), (9, 6)):  # a relaxation still running: its totals so far
        t.set_since(base, evals, iters)
    assert (t.evaluations, t.iterations) == (19, 11)
    assert (base.evaluations, base.iterations) == (10, 5)


def test_default_is_empty():
    assert RunTally() == RunTally(0, 0, 0.0)
