"""Perception: detectors (ground truth for the simulator, YOLO + MobileSAM optional) and goal points.

Both tables are plain registries (name -> ``"module:Class"``); every class has a frozen
``config_cls`` and a ``from_config(config)`` constructor, so ``agent.detector.name=...`` and
``agent.goal_point.name=...`` choose them (see :class:`semnav.config.Choice`).
"""

from __future__ import annotations

DETECTORS: dict[str, str] = {
    "ground_truth": "semnav.perception.oracle:GroundTruthDetector",
    "ultralytics": "semnav.perception.ultralytics:UltralyticsDetector",
}
"""Registered detectors: ``ground_truth`` (simulator labels) and ``ultralytics`` (YOLO + SAM, extra ``detect``)."""

GOAL_POINTS: dict[str, str] = {
    "closest": "semnav.perception.goal_point:ClosestPointExtractor",
}
"""Registered goal-point extractors: ``closest`` (the object point nearest the agent, from mask + depth)."""

VERIFIERS: dict[str, str] = {
    "none": "semnav.perception.verify:NoVerifier",
    "sim": "semnav.perception.verify:SimVerifier",
    "openai": "semnav.perception.verify:OpenAIVerifier",
}
"""Registered detection verifiers (:mod:`semnav.perception.verify`): ``none``, ``sim`` (the simulator's
stand-in) and ``openai`` (a yes/no question to an OpenAI-compatible VLM, extra ``vlm``)."""
