"""Campaigns: many seeded trials of a rig, run on a process pool or a Dask cluster, stored as they finish.

* ``arq_bench.campaign.store``  the SQLite results database (one committed row per finished trial);
* ``arq_bench.campaign.runner`` trial specs, seeded variation, the engine and the resume logic;
* ``arq_bench.campaign._testing`` cheap stand-in trial functions for tests and benchmarks.

Nothing here imports PyBullet: the trial function does, inside the worker.
"""

from .runner import (
    CampaignSummary,
    Engine,
    Trial,
    TrialSpec,
    opened,
    reach_scheduler,
    run_campaign,
    seeded_trials,
)
from .store import DuplicateTrialError, ResultStore

__all__ = ["CampaignSummary", "DuplicateTrialError", "Engine", "ResultStore", "Trial", "TrialSpec", "opened",
           "reach_scheduler", "run_campaign", "seeded_trials"]
