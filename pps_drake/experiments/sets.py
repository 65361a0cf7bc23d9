"""The names of the trial sets, as results files and reports use them, and where their blocks stand."""

REACH_SETS = ("exp3", "exp5", "exp6", "exp7")  # the reach evaluations on the same placements
EXP8_SETS = tuple(f"exp8_{name}" for name in REACH_SETS)  # Exp 8: each again with the reflex on
GRASP_SETS = (*EXP8_SETS, "exp11", "exp12")  # every grasp set with an outcome table


def evaluation_placement_key(seed: int, i: int) -> tuple[int, int, int]:
    """The rng key of the i-th single-block placement: the same placements for Exps 3-12 (and replays)."""
    return (seed, 1, i)
