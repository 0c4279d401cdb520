"""The named SemNav compositions (``--agent NAME``): overrides of :class:`~semnav.agents.semnav.SemNavConfig`.

Plain data, importing nothing, so that :data:`semnav.agents.AGENTS` is generated from these names
without importing the agent.
"""

from __future__ import annotations

from typing import Any

_VLFM_VALUE_MAP = {"confidence_floor": 0.25, "decision_threshold": 0.35}
_PLAIN_STOP = {"stop_rule": "distance", "tracker": {"min_hits": 1}, "revisits": 0}
_PIXELS = {"detector": {"name": "learned"}, "scorer": {"name": "learned"}, "verifier": {"name": "none"}}

VARIANTS: dict[str, dict[str, Any]] = {
    "semnav": {"planner": {"name": "lsp"}, "verifier": {"name": "sim"}},
    "semnav-paper": {
        "planner": {"name": "lsp", "success_cost": 3.0, "exploration_cost": 6.0, "cap": 16, "hysteresis_m": 0.0},
        "plan_every": 1, "score_every": 1, "scoring": {"rule": "every", "background": "off"}, "map": {"value": {"read_radius_m": 0.0}},
        **_PLAIN_STOP,
    },
    "semnav-authors": {
        "planner": {"name": "lsp", "success_cost": 1.0, "exploration_cost": 1.0, "cap": 16, "hysteresis_m": 0.0},
        "plan_every": 1, "selection": {"rule": "vlfm", "acyclic": True},
        "scoring": {"rule": "every", "background": "off"},
        "map": {"value": {**_VLFM_VALUE_MAP, "read": "median_nonzero", "unscored_prior": 0.0}}, **_PLAIN_STOP,
    },
    "semnav-greedy": {"planner": {"name": "greedy", "hysteresis": 0.0}, "verifier": {"name": "sim"}},
    "vlfm": {
        "planner": {"name": "greedy", "hysteresis": 0.0}, "plan_every": 1,
        "selection": {"rule": "vlfm", "acyclic": True}, "map": {"value": dict(_VLFM_VALUE_MAP)}, **_PLAIN_STOP,
    },
    "frontier": {"planner": {"name": "nearest"}, "use_values": False, "scorer": {"name": "constant"}},
    "semnav-pixels": {"planner": {"name": "lsp"}, **_PIXELS},
    "semnav-pixels-greedy": {"planner": {"name": "greedy", "hysteresis": 0.0}, **_PIXELS},
}
"""Named compositions (see the README and ``docs/fidelity.md``): overrides applied to :class:`~semnav.agents.semnav.SemNavConfig` defaults.

* ``semnav``: our best default: LSP over the value map (R_S 3 m, R_E 6 m). It differs from
  ``semnav-paper`` in what the paper does not state: at most 14 frontiers in the exact planner (the
  best by Smith's ratio), the current target kept unless another plan is 0.5 m cheaper, a re-plan
  every 4 steps (and when the target goes), P_S the maximum V within 0.5 m of the waypoint, and a
  confirmed stop (goal in view and re-detected, not only within 0.9 m). Every frame is scored
  (``scoring.rule=every``); a remote scorer's calls run in the background (``scoring.background=auto``)
  and their answers are fused into the views they are about when they come.
* ``semnav-paper``: everything the paper states and nothing it does not: LSP with R_S 3 / R_E 6 over all
  frontiers up to 16 (the exact DP's 100 ms step budget, ``benchmarks/bench_planner.py``; beyond 16 the
  16 best by Smith's ratio), re-planned every step with no stickiness, every frame scored and each
  answer awaited (``scoring.background=off``), P_S read at the frontier's waypoint cell, STOP when the
  goal point is within 0.9 m, and no going back to dropped goals when no frontier is left (``revisits=0``,
  as ``semnav-authors`` and ``vlfm``).
* ``semnav-authors``: the authors' public code (arnabGMU/vlfm_LSP): LSP with R_S = R_E = 1 (its
  defaults), VLFM's confidence floor 0.25 and 0.35 decision threshold, P_S the median of the non-zero V,
  VLFM's value stickiness (+0.01) and acyclic enforcer over the LSP ordering, re-planned every step,
  every frame scored and each answer awaited, STOP within 0.9 m.
* ``semnav-greedy``: highest P_S on ``semnav``'s value map, no stickiness (the paper's ablation).
* ``vlfm``: VLFM's rule (bdaiinstitute/vlfm ``itm_policy.py``): the highest value, kept while its value
  + 0.01 exceeds its value when chosen, the acyclic enforcer, VLFM's confidence floor and threshold,
  re-planned every step, STOP within 0.9 m (with our scorer and detector, not BLIP-2 and YOLO).
* ``frontier``: nearest frontier, no semantics (classical frontier exploration).
* ``semnav-pixels``: ``semnav`` reading no label at all: the learned detector and the learned scorer (the
  shipped network, extra ``learned``, :mod:`semnav.pixels`), no verifier (the detector's own mean class
  probability, ``agent.detector.min_score``, is the confidence a detection must reach).
* ``semnav-pixels-greedy``: ``semnav-greedy`` with the same learned parts (LSP against greedy under pixel noise).
"""
