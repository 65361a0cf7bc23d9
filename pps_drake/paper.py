"""The paper's reported figures, typed in from Juett and Kuipers (2019) for side-by-side tables.

Source: shared/paper/peripersonal_space_paper.txt (also shared/paper/reference_results.json). Physical
Baxter robot, one run, 40 target placements per evaluation.
"""

# Section 3.3, Experiment 1 results.
EXPERIMENT_1 = {
    "nodes": 3000,
    "chain_edges": 2999,
    "chain_edges_shorter_than_mean": 1614,
    "heuristic_edges_added": 108718,
    "total_edges": 111717,
    "complete_graph_edges": 4448500,
    "complete_graph_fraction": 111717 / 4448500,
}
