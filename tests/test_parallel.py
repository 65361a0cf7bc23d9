"""Trials on several worker processes give exactly what they give in this process."""
import json

import numpy as np

from pps_drake.parallel import TrialJob, TrialPool
from pps_drake.trials import plan_of


def test_two_workers_give_the_same_records_as_one(small_graph):
    graph, _, config = small_graph
    near = graph.neighbors(graph.home)[:4]  # short trials
    jobs = [TrialJob(f"t/{k}", (config.seed, 1, k), ("red",), k % 2 == 1,
                     ("plan", plan_of(graph, (int(n), None, {"policy": "test"}))))
            for k, n in enumerate(near)]
    jobs.append(TrialJob("t/reach", (config.seed, 1, 0), ("red",), False,  # a policy that chooses at home
                         ("reach", "exp6", {"mask": "hand", "cell": "neither"}, "f_c", (config.seed, 6, 0))))
    results = {}
    for workers in (1, 2):
        records = {}
        with TrialPool(config, graph, workers) as pool:
            pool.run(jobs, lambda job, record: records.__setitem__(job.key, record))
        results[workers] = json.dumps(records, sort_keys=True, default=lambda v: np.asarray(v).tolist())
    assert results[1] == results[2]
