"""Episode outcomes: the episode record, its metrics and its failure mode (pure functions).

A leaf package: it imports only the standard library and numpy, never :mod:`semnav.eval` or
:mod:`semnav.viz`, so both of those (and anything else) can depend on it without a cycle.

* :mod:`semnav.outcomes.metrics`: :class:`~semnav.outcomes.metrics.EpisodeRecord`, success, SPL,
  SoftSPL and their means.
* :mod:`semnav.outcomes.failures`: the failure mode of a finished episode.
"""
