"""The frontier-scoring prompt (the paper's, verbatim) and target-name mapping."""

from __future__ import annotations

from semnav import categories
from semnav.errors import ConfigError

DEFAULT_PROMPT_TEMPLATE = "Output only a floating point value denoting the likelihood of finding a {target} if I move in this direction."
"""The paper's prompt; ``{target}`` is replaced by the target's natural name."""

TARGET_PLACEHOLDER = "{target}"


def natural_name(target: str) -> str:
    """The name a VLM is asked about: the category's natural name (:func:`semnav.categories.natural_name`);
    a name that is no category (a synonym the user typed, a robot's "red mug") is asked about as given.

    >>> natural_name("tv_monitor"), natural_name("sofa"), natural_name("plant"), natural_name("coffee_table")
    ('tv', 'couch', 'potted plant', 'coffee table')
    >>> natural_name("television"), natural_name("my red mug")
    ('television', 'my red mug')
    """
    return categories.natural_name(target)


def check_template(template: str) -> None:
    """Raise :class:`~semnav.errors.ConfigError` unless ``template`` contains ``{target}``."""
    if TARGET_PLACEHOLDER not in template:
        raise ConfigError(f"prompt_template must contain {TARGET_PLACEHOLDER!r}, got {template!r}")


def format_prompt(target: str, template: str = DEFAULT_PROMPT_TEMPLATE) -> str:
    """The prompt for one target category (plain substitution; other braces are left as they are).

    >>> format_prompt("sofa")
    'Output only a floating point value denoting the likelihood of finding a couch if I move in this direction.'
    """
    check_template(template)
    return template.replace(TARGET_PLACEHOLDER, natural_name(target))
