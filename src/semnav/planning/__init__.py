"""Frontier choice: LSP expected cost (exact DP), greedy and nearest baselines; geodesic distances.

The planners are registered in :data:`semnav.registry.PLANNERS`."""

from __future__ import annotations

from semnav.planning.base import FrontierCandidates, PlanDecision, Planner
from semnav.planning.geodesic import DistanceMatrix, GeodesicConfig, geodesic_distances, geodesic_path
from semnav.planning.greedy import GreedyConfig, GreedyPlanner
from semnav.planning.lsp import LSPConfig, LSPPlan, LSPPlanner, expected_cost, lsp_plan
from semnav.planning.nearest import NearestConfig, NearestFrontierPlanner

__all__ = [
    "DistanceMatrix",
    "FrontierCandidates",
    "GeodesicConfig",
    "GreedyConfig",
    "GreedyPlanner",
    "LSPConfig",
    "LSPPlan",
    "LSPPlanner",
    "NearestConfig",
    "NearestFrontierPlanner",
    "PlanDecision",
    "Planner",
    "expected_cost",
    "geodesic_distances",
    "geodesic_path",
    "lsp_plan",
]
