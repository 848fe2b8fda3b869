"""The seed of each realization of a campaign (numpy only: the spec's box check uses it
at load time, before any job exists; ``susp_cli.sweep.grid`` gives it to the jobs)."""

from __future__ import annotations

import numpy as np


def realization_seed(seed: int, realization: int) -> int:
    """Seed [1] of realization ``realization`` of a campaign with ``run.seed = seed``.

    Derived with numpy's SeedSequence from (seed, realization), so different
    realizations (and campaigns with different seeds) get independent initial
    configurations; a job can be rerun alone with ``susp simulate --seed`` and
    this value (``susp run --dry-run`` lists it).
    """
    return int(np.random.SeedSequence([int(seed), int(realization)]).generate_state(1, dtype=np.uint32)[0])
