"""The SemNav agent: map -> VLM-scored frontiers -> planner -> local navigation, plus detection.

The package: :mod:`.config` (:class:`SemNavConfig`), :mod:`.agent` (:class:`SemNavAgent`, the loop),
:mod:`.state` (the per-episode state and counters), :mod:`.shared` (the parts the behaviours share) and
:mod:`.behaviours` (spin, escape, explore, approach, verify: one class each, with its own state).

Modes (:class:`~semnav.datatypes.Mode`, in every :class:`~semnav.datatypes.StepRecord`):

* ``spin``: an initial full turn in place (``embodiment.turns_per_circle`` left turns).
* ``explore``: choose a frontier with the planner (LSP, greedy or nearest) over P_S read from the
  value map and geodesic distances on the agent's own map; walk to its waypoint.
* ``approach``: a confirmed detection of the target gives a goal point; walk until it is within
  ``stop_radius_m`` and in view, re-detected in the current frame.
* ``stop``: STOP was sent (goal reached, or no frontier left and nothing detected).

Parts are chosen by name (``agent.<part>.name=...``), each from its registry with its own config:
``scorer``, ``planner``, ``detector``, ``goal_point``, ``verifier`` and ``controller`` (the tables of
:mod:`semnav.registry`). Step, turn, radius and camera come from
the :class:`~semnav.datatypes.Embodiment` the agent is built with.

One grid per planning step: the frontier planner's distances and the follower's path come from the
same :class:`~semnav.planning.fields.NavGrid` and its distance fields (``grid_cell_m`` cells, the
ANY coarsening rule, traversable = explored free cells bridged ``bridge_cells`` into navigable
unknown cells), so a frontier the planner calls reachable is one the follower can reach.

Robustness: a MOVE_FORWARD that does not move the agent (gps unchanged) is a collision: the cells
in front are marked as obstacles and the path re-planned; goals whose geodesic distance stops
shrinking (:class:`~semnav.navigation.NavStatus` STUCK) are blacklisted (frontiers) or rejected
(goal points); after repeated collisions the agent escapes by turning away. The agent reads only the
observation, except that parts that declare ``needs_labels`` (the ground-truth detector and the
simulator-semantics scorer) make it declare the privileged field ``labels``.
"""

from __future__ import annotations

from semnav.agents.semnav.agent import SemNavAgent
from semnav.agents.semnav.config import STOP_RULES, SemNavConfig

__all__ = ["STOP_RULES", "SemNavAgent", "SemNavConfig"]
