"""Frontier scorers: image (+ target) -> likelihood in [0, 1] of finding the target that way.

Implementations (registered in :data:`semnav.registry.SCORERS`, built with
:func:`semnav.registry.make` ``("scorer", name, mapping)``):

* ``"sim"``: :class:`~semnav.scoring.sim_semantic.SimSemanticScorer`, the default on the embedded
  simulator, a stand-in for a VLM that judges the ground-truth labels of the visible pixels.
* ``"openai"``: :class:`~semnav.scoring.openai_vlm.OpenAIVLMScorer`, GPT-4o or any
  OpenAI-compatible endpoint (extra ``vlm``).
* ``"blip2"``: :class:`~semnav.scoring.blip2_itm.Blip2ITMScorer`, VLFM's BLIP-2 matching (extra ``blip2``).
* ``"constant"``: :class:`~semnav.scoring.constant.ConstantScorer`, a no-semantics baseline.

Every scorer has ``score(rgb, target, labels=None) -> float`` (the
:class:`~semnav.interfaces.FrontierScorer` protocol) and ``usage() -> VLMUsage``. The VLM client they
share with the verifier (prompts, parsing, cache, usage counters, retries) is :mod:`semnav.vlm`.
Importing this package imports no optional dependency.
"""

from __future__ import annotations

from semnav.interfaces import FrontierScorer

__all__ = ["FrontierScorer"]
