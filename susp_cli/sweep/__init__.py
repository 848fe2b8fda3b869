"""Campaigns: grid expansion, job identity, executors, per-job storage, combining, resume.

``susp run`` is :func:`susp_cli.sweep.runner.run_campaign`.  This package
knows nothing of the physics: it runs the engine's ``run_job``
(``susp_cli.jobrun``) once per job.  Modules: ``grid`` (jobs and their ids),
``executors`` (local pool, dask), ``storage`` (job files, results.nc),
``lock``, ``cost`` (dry-run estimates), ``display``, ``runner``.  Nothing is
imported here, so worker processes load only what a job needs.
"""
