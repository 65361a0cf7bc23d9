"""Every rate with its 95 % binomial interval, and the paper's figure placed against it."""
import numpy as np

from pps_drake.report import paper
from pps_drake.report.tables import (
    grasp_outcome_table,
    meet_rate_table,
    paper_meet_rates,
    placements_with_candidates,
    reliability_table,
)
from pps_drake.report.uncertainty import against, binomial_interval, count_of, rate_cell
from pps_drake.sweep import spread, trial_counts


def test_wilson_intervals_match_the_formula_and_stay_within_zero_and_one():
    for k, n in [(0, 40), (1, 40), (20, 40), (39, 40), (40, 40), (3, 7)]:
        z = 1.959963984540054
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        low, high = binomial_interval(k, n)
        assert np.allclose([low, high], [max(0.0, centre - half), min(1.0, centre + half)], atol=1e-9)
        assert 0.0 <= low <= p <= high <= 1.0
    assert binomial_interval(0, 0) == (0.0, 1.0)
    assert rate_cell(0.0, 40) == "0.0% [0.0, 8.8]"
    assert count_of(0.425, 40) == 17


def test_the_paper_is_placed_inside_above_or_below():
    assert against(0.5, (0.3, 0.6)) == "inside" and against(1.0, (0.28, 0.58)) == "above"
    assert against(0.05, (0.5, 0.78)) == "below" and against(None, (0.0, 1.0)) == ""


def test_the_meet_rates_of_the_papers_exp4_tables_are_its_own_counts():
    rates = paper_meet_rates()
    assert rates["observations"] == 306
    assert count_of(rates["meet_rates"]["palm"]["mask"], 306) == 39  # the paper's palm mask: 39 of 306
    assert count_of(rates["meet_rates"]["palm"]["depth"], 306) == 95
    table = "\n".join(meet_rate_table({k: v for k, v in paper.EXPERIMENT_4.items() if k != "chosen"}, 39, 40))  # the paper against itself: inside, every row
    assert table.count("| inside |") == 6 and "12.7% (39/306)" in table and "39 of 40 placements" in table


def test_placements_with_candidates_count_only_a_nonempty_candidate_set():
    trials = [{"info": {"policy": "random candidate", "candidates": 4}},
              {"info": {"policy": "no candidates: random node"}}, {"info": {"policy": "random node"}}]
    assert placements_with_candidates(trials) == 1


def test_report_tables_carry_intervals_and_where_the_paper_lies():
    reliability = {name: {"l": 0.425, "m": 0.5, "r": 0.5} for name in ("exp3", "exp5", "exp6", "exp7")}
    table = "\n".join(reliability_table(reliability, dict.fromkeys(reliability, 40)))
    assert "42.5% [28.5, 57.8]" in table
    assert "| 100.0% | above |" in table and "| 20.0% | below |" in table
    outcomes = {"grasp": 0.5, "weak_grasp": 0.0, "palmar_bump": 0.2, "bump": 0.2, "miss": 0.1}
    grasp = {"exp12": {"trials": 40, "outcomes": outcomes, "ground_truth_grasp_rate": 0.5, "agreement": 1.0,
                       "grasp_agreement": 1.0}}
    assert "50.0% [35.2, 64.8] (50.0%, inside)" in "\n".join(grasp_outcome_table(grasp))


def test_a_sweep_pools_each_rates_trials_into_one_binomial_interval():
    results = {s: {"reach_reliability": {"exp7": {"l": rate, "m": rate, "r": rate}}, "reach_trials": {"exp7": 40}}
               for s, rate in ((0, 0.0), (1, 0.05))}
    per_seed = {s: {"reach.exp7.l": r["reach_reliability"]["exp7"]["l"]} for s, r in results.items()}
    s = spread(per_seed, {seed: trial_counts(r) for seed, r in results.items()})["reach.exp7.l"]
    assert s["pooled"]["successes"] == 2 and s["pooled"]["trials"] == 80
    assert np.allclose(s["pooled"]["ci95"], binomial_interval(2, 80))
    assert s["pooled"]["paper_against"] == "above"
    assert s["ci95"][0] == 0.0  # the t-interval over seeds, clipped to [0, 1] for a rate


def test_the_report_keeps_held_in_figures_apart_from_predictions():
    from pps_drake.report.tables import held_in_and_predicted
    tables = {k: v for k, v in paper.EXPERIMENT_4.items() if k != "chosen"}
    results = {"exp1": {"chain_edges_shorter_than_mean": 1600, "heuristic_edges_added": 12000},
               "exp2": {"trajectories": 95, "cluster_sizes": {"bump": 20, "no_change": 265}},
               "exp4": {"tables": tables, "meet_rates": paper_meet_rates()["meet_rates"], "observations": 306},
               "exp5": {"placements_with_candidates": 32, "placements": 40},
               "reach_reliability": {n: {"l": 0.4, "m": 0.5, "r": 0.5} for n in ("exp3", "exp5", "exp6", "exp7")},
               "reach_trials": dict.fromkeys(("exp3", "exp5", "exp6", "exp7"), 40)}
    text = "\n".join(held_in_and_predicted(results))
    held, predicted = text.split("| predicted |")
    assert "Exp 4 palm mask meets | 12.7% [9.5, 16.9] | 12.7% |" in held and "100 (95 for 20)" in held
    assert "32 of 40 | 39 of 40" in held and "reach l" not in held
    assert "| Exp 7 reach l | 40.0% [26.3, 55.4] | 100.0% | above |" in predicted
    assert held_in_and_predicted({"seed": 0}) == []  # babbling not yet done: nothing to split
