"""Episode measures: plug-ins updated once per step, shared by every env and the runner.

In the spirit of habitat-lab's ``Measure``: each measure is reset with the episode, updated with the
facts of every step (:class:`~semnav.measures.base.StepFacts`: what the world did, and the agent's
step record when a runner drives it) and asked for its :meth:`~semnav.measures.base.Measure.result`,
the named values it adds to an env's info or an episode record's ``extra``.

* :mod:`semnav.measures.base`: the :class:`~semnav.measures.base.Measure` protocol, the step facts,
  the goal protocol and :class:`~semnav.measures.base.MeasureSet`.
* :mod:`semnav.measures.navigation`: success, SPL, SoftSPL, distance to goal, path length, collisions
  (what :class:`~semnav.sim.task.ObjectNavTask`, the Gymnasium env and the habitat adapter report).
* :mod:`semnav.measures.steps`: the per-step statistics a record's ``extra`` keeps (collision steps and
  streaks, target in view, saw target, modes, failure hint, counters, agent-map snapshots).

Imports only :mod:`semnav.datatypes`, :mod:`semnav.categories` and :mod:`semnav.outcomes`, so the
simulator, the envs and evaluation can all use it.

Adding a measure: write a class with ``reset(episode)``, ``update(facts)`` and ``result()`` (returning
the keys it adds, in a fixed order; a measure that reads another takes it in its constructor and is
updated after it). For an env's ``info``, pass it to :class:`~semnav.sim.task.ObjectNavTask`
(``ObjectNavTask([MyMeasure()])``, read ``env.task.measures.result()``); for every episode record's
``extra``, add it to :func:`~semnav.measures.steps.step_measures` (the record's key order is that list's
order, so put it last to keep older records' JSON identical).
"""
