"""Perception: detectors (ground truth for the simulator, YOLO + MobileSAM optional), goal points, verifiers.

Each kind is registered in :mod:`semnav.registry` (:data:`~semnav.registry.DETECTORS`,
:data:`~semnav.registry.GOAL_POINTS`, :data:`~semnav.registry.VERIFIERS`); every class has a frozen
``config_cls`` and a ``from_config(config)`` constructor, so ``agent.detector.name=...``,
``agent.goal_point.name=...`` and ``agent.verifier.name=...`` choose them (see :class:`semnav.config.Choice`).
"""
