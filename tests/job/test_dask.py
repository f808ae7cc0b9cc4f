"""A job runs on a Dask cluster of worker processes exactly as here, and its result comes back."""

import os
import pickle

import numpy as np
from distributed import Client, LocalCluster

from rik_pin.job import OPTIMUM, Choice, SampledEntries, SolveJob, run_job
from rik_pin.kinematics import ArmSpec


def test_run_job_on_a_local_cluster_of_processes_equals_the_local_run():
    jobs = [
        SolveJob(ArmSpec(robot="pend5"), entries=SampledEntries(6, seed=seed), timing=None)
        for seed in (1, 2)
    ]
    jobs.append(  # a chosen, timed job: the optimum's SLSQP and toppra run on the worker too
        SolveJob(
            ArmSpec(robot="pend3"),
            entries=SampledEntries(8, seed=3),
            choice=Choice(select="lhat", top=2, optimize="lhat", variant="0m"),
        )  # fmt: skip
    )
    local = [run_job(job) for job in jobs]
    with (
        LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        remote = client.gather(client.map(run_job, jobs))
        pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids  # really other processes
    for here, there in zip(local, remote, strict=True):
        assert there.job == here.job
        assert len(there.candidates) == len(here.candidates)
        np.testing.assert_array_equal(there.entry_index, here.entry_index)
        # Dask workers run BLAS on one thread (OMP_NUM_THREADS=1), so the optimiser's SLSQP
        # rounds differently in the last bits and the optimum moves by ~1e-8 rad; its cycle
        # time moves by up to ~5e-4 relative (the limit check after toppra slows a whole
        # profile down where one fine sample exceeds a limit). Loops from the sampled
        # entries see identical inputs and must agree exactly.
        rows = zip(there.entry_index, there.candidates, here.candidates, strict=True)
        for i, (entry, a, b) in enumerate(rows):
            assert a.status is b.status
            if entry == OPTIMUM:
                np.testing.assert_allclose(a.length_rad, b.length_rad, rtol=1e-8)
                np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-6)
                np.testing.assert_allclose(there.cycle_times[i], here.cycle_times[i], rtol=1e-3)
            else:
                assert a == b
                np.testing.assert_equal(there.cycle_times[i], here.cycle_times[i])
        np.testing.assert_array_equal(there.order, here.order)
        assert pickle.loads(pickle.dumps(there)) == there
