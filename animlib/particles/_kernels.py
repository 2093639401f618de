"""Private fast internals of the particle system (read the formulas elsewhere).

* ``_compaction_plan`` / ``_compact`` -- swap-remove compaction of the
  particle arrays in :func:`animlib.particles.step` (one contiguous copy plus
  O(deaths) moves instead of a gather of every row; the order of the
  survivors is not kept);
* ``_EPS`` -- the floor below which a length counts as zero.
"""

from __future__ import annotations

import numpy as np

__all__ = [
]


_EPS = 1e-12


def _compaction_plan(alive_mask):
    """Swap-remove plan: keep rows [0, n_alive) and fill their holes from living rows beyond.

    Returns ``(n_alive, holes, sources)``: the output is ``values[:n_alive]`` with
    ``out[holes] = values[sources]`` — one contiguous copy plus O(deaths) moves,
    instead of a gather of every row (the particles' order is not kept).
    """
    n_alive = int(np.count_nonzero(alive_mask))
    holes = np.flatnonzero(~alive_mask[:n_alive])
    sources = n_alive + np.flatnonzero(alive_mask[n_alive:])
    return n_alive, holes, sources


def _compact(values, plan, extra):
    """The living rows of ``values`` (by ``plan``) followed by the rows of ``extra``, one copy."""
    n_alive, holes, sources = plan
    total = n_alive + sum(e.shape[0] for e in extra)
    out = np.empty((total,) + values.shape[1:], dtype=values.dtype)
    out[:n_alive] = values[:n_alive]
    if holes.size:
        out[holes] = values[sources]
    start = n_alive
    for e in extra:
        out[start:start + e.shape[0]] = e
        start += e.shape[0]
    return out
