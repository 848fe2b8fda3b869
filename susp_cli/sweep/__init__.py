"""Campaigns: grid expansion, job identity, executors, per-job storage, combining, resume.

``susp run`` is :func:`susp_cli.sweep.runner.run_campaign`; this package knows
nothing of the physics: it runs the engine's ``run_job`` (ENGINE_CONTRACT) per job.
"""

from susp_cli.sweep.grid import Job, expand, job_id, realization_seed

__all__ = ["Job", "expand", "job_id", "realization_seed"]
