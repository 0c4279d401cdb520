"""parse_likelihood: every accepted form, the rejections, and the clamping rules."""

from __future__ import annotations

import pytest

from semnav.vlm.parse import parse_likelihood


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0.7", 0.7),
        ("0.70", 0.7),
        ("Likelihood: 0.7", 0.7),
        ("70%", 0.7),
        ("70 %", 0.7),
        ("70 percent", 0.7),
        ("7/10", 0.7),
        ("7 / 10", 0.7),
        ("3/4", 0.75),
        ("7 out of 10", 0.7),
        (".7", 0.7),
        ("0.7.", 0.7),
        ("The likelihood is 0.65 (moderate)", 0.65),
        ("**0.85**", 0.85),
        ("0.8\n", 0.8),
        ("likelihood=0.9;", 0.9),
        ("7e-1", 0.7),
        ("0", 0.0),
        ("1", 1.0),
        ("1.0", 1.0),
        ("0.7 (70%)", 0.7),  # two forms, one value
        ("0.5, i.e. 50%, or 1/2", 0.5),
        ("On a scale of 0 to 1: 0.7", 0.7),  # the scale is not an answer
        ("Between 0 and 1, I'd say 0.3", 0.3),
        ("[0, 1] -> 0.4", 0.4),
        ("0-1 scale: 0.2", 0.2),
        ("gpt-4o thinks 0.8", 0.8),  # a number inside a word is not a candidate
    ],
)
def test_accepted_forms(text: str, expected: float) -> None:
    assert parse_likelihood(text) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("text", "expected"),
    [("120%", 1.0), ("12/10", 1.0), ("-0.2", 0.0), ("-5%", 0.0)],
)
def test_known_scales_are_clamped(text: str, expected: float) -> None:
    assert parse_likelihood(text) == expected


@pytest.mark.parametrize(
    "text",
    [
        None,
        "",
        "   ",
        "I cannot tell from this image.",
        "7",  # a bare number above 1: 0-10 or 0-100 scale? rejected
        "70",
        "1.5",
        "between 0.6 and 0.8",  # conflicting numbers
        "0.3 or 0.4",
        "0.5-0.7",
        "3/0",  # zero denominator
        "0.7 but 8/10 if the door is open",
        "inf",
        "nan",
    ],
)
def test_rejected_answers_read_none(text: str | None) -> None:
    assert parse_likelihood(text) is None


def test_agreement_tolerance_is_one_millionth() -> None:
    assert parse_likelihood("0.333333 or 1/3") == pytest.approx(0.333333)  # differ by 3.3e-7
    assert parse_likelihood("0.33 or 1/3") is None  # differ by 3.3e-3
