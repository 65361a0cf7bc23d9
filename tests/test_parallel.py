"""Trials on several worker processes give exactly what they give in this process."""
import json

import numpy as np

from pps_drake.agent.policies import plan_of
from pps_drake.experiments.pool import TrialPool, available_cores, worker_count
from pps_drake.experiments.runner import FixedPlan, ReachChoice, RunnerFactory, TrialJob


def test_two_workers_give_the_same_records_as_one(small_graph):
    graph, _, config = small_graph
    near = graph.neighbors(graph.home)[:4]  # short trials
    jobs = [TrialJob(f"t/{k}", (config.seed, 1, k), ("red",), k % 2 == 1,
                     FixedPlan(plan_of(graph, (int(n), None, {"policy": "test"}))))
            for k, n in enumerate(near)]
    jobs.append(TrialJob("t/reach", (config.seed, 1, 0), ("red",), False,  # a policy that chooses at home
                         ReachChoice("exp6", {"mask": "hand", "cell": "neither"}, "f_c", (config.seed, 6, 0))))
    results = {}
    for workers in (1, 2):
        records = {}
        with TrialPool(RunnerFactory.of(config, graph), workers) as pool:
            pool.run(jobs, lambda job, record, records=records: records.__setitem__(job.key, record))
        results[workers] = json.dumps(records, sort_keys=True, default=lambda v: np.asarray(v).tolist())
    assert results[1] == results[2]


def test_the_generic_pool_runs_any_picklable_runner():
    with TrialPool(Squarer, 2) as pool:
        got = {}
        pool.run(range(6), lambda job, result: got.__setitem__(job, result))
    assert got == {k: k * k for k in range(6)}
    assert worker_count(0) == available_cores() >= 1 and worker_count(3) == 3


class Squarer:
    """A runner factory and runner at once: the pool knows nothing of trials."""

    def __call__(self, job=None):
        return self if job is None else job * job
