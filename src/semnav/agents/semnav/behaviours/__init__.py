"""The SemNav agent's behaviours, one per mode: each a class with its own per-episode state.

* :class:`~.spin.Spin`: turns in place (the initial full turn, a last look before giving up).
* :class:`~.escape.Escape`: counts collisions and turns away after repeated ones.
* :class:`~.explore.Explore`: frontier choice by the planner and the walk to its waypoint.
* :class:`~.approach.Approach`: the walk to a confirmed goal point, and the stop there.
* :class:`~.verify.Verify`: the verifier's second look at a goal (when first confirmed, before STOP).

A behaviour's ``new_state()`` makes its state for a new episode; the agent keeps them all in one
:class:`~semnav.agents.semnav.state.EpisodeState`.
"""
