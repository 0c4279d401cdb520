"""Frontier choice: LSP expected cost (exact DP), greedy and nearest baselines; geodesic distances.

The planners are registered in :data:`semnav.registry.PLANNERS`."""

from __future__ import annotations

from semnav.planning.geodesic import COARSE_CELL_M, geodesic_distances, geodesic_path
from semnav.planning.lsp import LSPConfig, LSPPlan, LSPPlanner, expected_cost, lsp_plan
from semnav.planning.ranked import (
    GreedyConfig,
    GreedyPlanner,
    NearestConfig,
    NearestFrontierPlanner,
    RankedPlanner,
)

__all__ = [
    "COARSE_CELL_M",
    "GreedyConfig",
    "GreedyPlanner",
    "LSPConfig",
    "LSPPlan",
    "LSPPlanner",
    "NearestConfig",
    "NearestFrontierPlanner",
    "RankedPlanner",
    "expected_cost",
    "geodesic_distances",
    "geodesic_path",
    "lsp_plan",
]
