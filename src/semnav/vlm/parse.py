"""Turn a model's free-text answer into a likelihood in [0, 1].

Rules (:func:`parse_likelihood`):

* Every number in the answer is a *candidate*, read in one of four forms:

  - a fraction ``a/b`` (``"7/10"`` -> 0.7),
  - ``a out of b`` (``"7 out of 10"`` -> 0.7),
  - a percentage ``a%``, ``a %`` or ``a percent`` (``"70%"`` -> 0.7),
  - a bare number (``"0.7"``, ``".7"``, ``"0.70"``, ``"1"``, ``"7e-1"``).

* Scale mentions such as ``"0 to 1"``, ``"between 0 and 1"``, ``"0-1"``, ``"[0, 1]"`` are removed
  first, so ``"On a scale of 0 to 1: 0.7"`` reads 0.7.
* A fraction, ratio or percentage is clamped to [0, 1] (``"120%"`` -> 1.0); so is a negative bare
  number (``"-0.1"`` -> 0.0).
* A bare number **greater than 1** is rejected: its scale is unknown (``"7"`` may mean 7/10 and
  ``"70"`` 70/100), and guessing would inject confident errors. The answer then reads None.
* All candidates must agree (within 1e-6): ``"0.7 (70%)"`` reads 0.7, while ``"between 0.6 and
  0.8"`` or ``"0.3 or 0.4"`` read None.
* No candidate (``"I cannot tell"``, ``""``) reads None.

None means "no single likelihood"; scorers then return their documented neutral fallback and
count a parse failure. Decimal commas (``"0,7"``) are not supported (they read as two numbers).

>>> parse_likelihood("Likelihood: 0.7.")
0.7
>>> parse_likelihood("7/10")
0.7
>>> parse_likelihood("70%")
0.7
>>> parse_likelihood("7") is None
True
"""

from __future__ import annotations

import math
import re

_NUM = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
# A number must not continue a word or another number ("gpt-4o", "v1.2", "H2O" are not answers).
_START = r"(?<![A-Za-z0-9_.])"
_END = r"(?![A-Za-z0-9_])"

_CANDIDATE = re.compile(
    _START
    + r"(?:"
    + rf"(?P<fnum>{_NUM})\s*/\s*(?P<fden>{_NUM})"
    + rf"|(?P<onum>{_NUM})\s+out\s+of\s+(?P<oden>{_NUM})"
    + rf"|(?P<pnum>{_NUM})\s*(?:%|percent\b|per\s+cent\b)"
    + rf"|(?P<bare>{_NUM}){_END}"
    + r")",
    re.IGNORECASE,
)

_ZERO = r"0(?:\.0*)?"
_ONE = r"1(?:\.0*)?"
_SCALE = re.compile(
    r"(?:"
    + rf"(?:from|between)?\s*{_START}{_ZERO}\s*(?:to|and|-|–|—|\.\.)\s*{_ONE}{_END}"
    + rf"|[\[(]\s*{_ZERO}\s*,\s*{_ONE}\s*[\])]"
    + r")",
    re.IGNORECASE,
)

_AGREE = 1e-6


def _clamp(x: float) -> float:
    return min(1.0, max(0.0, x))


def parse_likelihood(text: str | None) -> float | None:
    """Read one likelihood in [0, 1] from a model answer, or None (see the module rules).

    Args:
        text: the answer text (any length; None reads None).

    Returns:
        The likelihood in [0, 1], or None when the text holds no number, a bare number above 1, a
        zero denominator, or numbers that disagree.

    >>> parse_likelihood("The likelihood is 0.65 (moderate)")
    0.65
    >>> parse_likelihood("between 0.6 and 0.8") is None
    True
    """
    if not text:
        return None
    cleaned = _SCALE.sub(" ", text)
    values: list[float] = []
    for m in _CANDIDATE.finditer(cleaned):
        if m.group("bare") is not None:
            v = float(m.group("bare"))
            if v > 1.0:
                return None
            v = _clamp(v)
        elif m.group("pnum") is not None:
            v = _clamp(float(m.group("pnum")) / 100.0)
        else:
            num = m.group("fnum") if m.group("fnum") is not None else m.group("onum")
            den = m.group("fden") if m.group("fden") is not None else m.group("oden")
            d = float(den)
            if d <= 0.0:
                return None
            v = _clamp(float(num) / d)
        if not math.isfinite(v):
            return None
        values.append(v)
    if not values:
        return None
    first = values[0]
    if any(abs(v - first) > _AGREE for v in values[1:]):
        return None
    return first


_YES = re.compile(r"^\W*(yes|yeah|yep|true)\b", re.IGNORECASE)
_NO = re.compile(r"^\W*(no|nope|false)\b", re.IGNORECASE)


def parse_yes_no(text: str | None) -> float | None:
    """1.0 for an answer that starts with yes, 0.0 for one that starts with no, else None.

    >>> parse_yes_no("Yes."), parse_yes_no("no, it is a chair"), parse_yes_no("Maybe")
    (1.0, 0.0, None)
    """
    if not text:
        return None
    if _YES.match(text):
        return 1.0
    if _NO.match(text):
        return 0.0
    return None
