"""The config layer refuses every bad setting with one ConfigError naming the key (issue 13, items 4 and 7).

Before: ``--set sim.width=.nan`` was a raw ValueError, ``agent.map.depth_stride=.inf`` an
OverflowError, ``agent.lsp.success_cost=.nan`` was accepted and crashed writing ``config.json``
("Out of range float") after the output folder had been created, and ``agent.scorer.base_url``
with ``user:secret@`` was stored in clear. Now every non-finite number anywhere, every value of the
wrong type and every out-of-range physical setting is a :class:`~semnav.errors.ConfigError` naming
the dotted key, raised while the settings are read; stored configs carry no URL credentials.
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semnav._compat import type_hints
from semnav.agents.oracle import OracleConfig
from semnav.agents.semnav import SemNavConfig
from semnav.cli import main
from semnav.config import NOT_SETTINGS, Choice, from_mapping, parse_overrides, to_dict
from semnav.datatypes import CameraSpec, Embodiment
from semnav.errors import ConfigError, SemNavError
from semnav.eval.run_config import RunConfig
from semnav.planning.lsp import LSPConfig
from semnav.registry import lookup, table
from semnav.sim.env import SimConfig
from semnav.sim.episodes import SamplerConfig
from semnav.sim.procedural import ProceduralConfig


def _run(*sets: str) -> RunConfig:
    return from_mapping(RunConfig, parse_overrides(list(sets)))


def _config_classes() -> list[tuple[type, str]]:
    """Every config dataclass a run reads, with the key prefix its fields have (choices: each part)."""
    out: list[tuple[type, str]] = []
    seen: set[type] = set()

    def walk(cls: type, where: str) -> None:
        if cls in seen:
            return
        seen.add(cls)
        out.append((cls, where))
        hints = type_hints(cls)
        for f in dataclasses.fields(cls):
            spec = f.metadata.get("choice")
            if spec is not None:
                for name in table(spec[0]):
                    walk(lookup(spec[0], name).config_cls, f"{where}.{f.name}")
            elif dataclasses.is_dataclass(hints[f.name]):
                walk(hints[f.name], f"{where}.{f.name}")

    for cls, where in ((SimConfig, "sim"), (SamplerConfig, "sampler"), (ProceduralConfig, "procedural"),
                       (SemNavConfig, "agent"), (OracleConfig, "agent")):
        walk(cls, where)
    return out


CLASSES = _config_classes()


def _numeric_fields() -> list[tuple[type, str, str, Any]]:
    rows = []
    for cls, where in CLASSES:
        hints = type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            args = typing.get_args(tp) if typing.get_origin(tp) is typing.Union else (tp,)
            if any(a in (int, float) for a in args) and f"{where}.{f.name}" not in NOT_SETTINGS:
                rows.append((cls, where, f.name, tp))
    return rows


NUMERIC = _numeric_fields()


def test_the_walk_covers_the_settings_of_the_issue() -> None:
    keys = {f"{where}.{name}" for _, where, name, _ in NUMERIC}
    assert {"sim.hfov_deg", "sim.min_depth", "sim.grid_resolution", "sim.camera_height", "sim.agent_radius",
            "agent.planner.success_cost", "agent.map.max_extent_m", "sampler.min_geodesic", "procedural.clutter"} <= keys
    assert len(NUMERIC) > 80


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "nan", "1e999"])
def test_every_numeric_field_refuses_non_finite_numbers(bad: Any) -> None:
    for cls, where, name, _ in NUMERIC:
        with pytest.raises(ConfigError, match=rf"^{where}\.{name}: expected (a finite number|an integer|a number)"):
            from_mapping(cls, {name: bad}, where)


@pytest.mark.parametrize(("setting", "message"), [
    ("sim.hfov_deg=-10", r"^sim\.hfov_deg must be in \(0, 180\) degrees, got -10\.0$"),
    ("sim.hfov_deg=180", r"^sim\.hfov_deg must be in \(0, 180\) degrees"),
    ("sim.hfov_deg=.nan", r"^sim\.hfov_deg: expected a finite number, got nan$"),
    ("sim.min_depth=6", r"^sim\.min_depth must be less than max_depth, got min_depth=6\.0, max_depth=5\.0"),
    ("sim.max_depth=.inf", r"^sim\.max_depth: expected a finite number"),
    ("sim.grid_resolution=0", r"^sim\.grid_resolution must be in \[0\.01, 1\.0\] metres"),
    ("sim.grid_resolution=1e-6", r"^sim\.grid_resolution must be in"),
    ("sim.camera_height=-1", r"^sim\.camera_height must be a positive number"),
    ("sim.agent_radius=-1", r"^sim\.agent_radius must be >= 0 metres"),
    ("sim.width=100000", r"^sim\.width must be in \[8, 4096\] pixels"),
    ("sim.height=0", r"^sim\.height must be in \[8, 4096\] pixels"),
    ("sim.width=.nan", r"^sim\.width: expected a finite number, got nan$"),
    ("sim.width=64.5", r"^sim\.width: expected an integer"),
    ("sim.max_steps=1e400", r"^sim\.max_steps: expected a finite number"),
    ("sampler.success_distance=1.5", r"^sampler\.success_distance is not a setting: .*sim\.success_distance"),
    ("procedural.agent_radius=0.3", r"^procedural\.agent_radius is not a setting: .*sim\.agent_radius"),
    ("procedural.clutter=-1", r"^procedural: ProceduralConfig: clutter must be >= 0"),
    ("sampler.min_geodesic=40", r"^sampler\.max_geodesic must be finite and >= min_geodesic"),
    ("sampler.episodes_per_house=0", r"^sampler\.episodes_per_house must be >= 1"),
    ("agent.lsp.success_cost=.nan", r"^agent\.lsp\.success_cost: expected a finite number, got nan$"),
    ("agent.planner.success_cost=.nan", r"^agent\.planner\.success_cost: expected a finite number"),
    ("agent.map.depth_stride=.inf", r"^agent\.map\.depth_stride: expected a finite number"),
    ("agent.scorer.noise_sigma=-.inf", r"^agent\.scorer\.noise_sigma: expected a finite number"),
    ("agent.anything.deep.key=.nan", r"^agent\.anything\.deep\.key: expected a finite number"),
])
def test_bad_settings_are_one_config_error_naming_the_key(setting: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        _run(setting)


@pytest.mark.parametrize(("overrides", "message"), [
    ({"planner": {"success_cost": -1}}, r"^agent\.planner\.success_cost must be a finite number >= 0 metres"),
    ({"planner": {"exploration_cost": -0.5}}, r"^agent\.planner\.exploration_cost must be a finite number >= 0"),
    ({"planner": {"cap": "many"}}, r"^agent\.planner\.cap: expected an integer"),
    ({"map": {"initial_half_size_m": 1e300}}, r"^agent\.map\.initial_half_size_m must be at most max_extent_m / 2"),
    ({"map": {"resolution_m": 0.0}}, r"^agent\.map\.resolution_m must be in"),
    ({"scorer": {"name": "openai", "model": {"a": 1}}}, r"^agent\.scorer\.model: expected a string"),
])
def test_agent_settings_are_range_checked_with_the_key(overrides: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        from_mapping(SemNavConfig, overrides, "agent")


def test_configs_built_directly_check_their_ranges_too() -> None:
    with pytest.raises(ValueError, match="success_cost must be a finite number"):
        LSPConfig(success_cost=math.nan)
    with pytest.raises(ValueError, match="hysteresis_m"):
        LSPConfig(hysteresis_m=math.inf)
    with pytest.raises(ValueError, match="camera width must be an integer"):
        CameraSpec(width=64.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at most 16384 pixels"):
        CameraSpec(width=100_000)
    with pytest.raises(ValueError, match="agent_radius_m"):
        Embodiment(agent_radius_m=-1.0)


def test_a_good_run_config_is_unchanged() -> None:
    cfg = _run("sim.width=160", "sim.height=120", "sim.hfov_deg=90", "agent.planner.success_cost=2", "sampler.min_geodesic=2")
    assert (cfg.sim.width, cfg.sim.height, cfg.sim.hfov_deg) == (160, 120, 90.0)
    assert cfg.agent == {"planner": {"success_cost": 2}} and cfg.sampler.min_geodesic == 2.0
    assert from_mapping(SimConfig, {"width": "320", "max_steps": "1e3", "hfov_deg": 79}) == SimConfig(width=320, max_steps=1000)


# --------------------------------------------------------------------------------- the CLI path
@pytest.mark.parametrize("setting", [
    "sim.hfov_deg=-10", "sim.hfov_deg=.nan", "sim.min_depth=6", "sim.grid_resolution=0", "sim.camera_height=-1",
    "sim.agent_radius=-1", "sim.width=.nan", "agent.lsp.success_cost=.nan", "agent.planner.success_cost=.nan",
])
def test_cli_eval_prints_one_line_exits_2_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                              setting: str) -> None:
    """Before: tracebacks (exit 1) for ``.nan`` in integer and agent settings, and for the agent ones a
    folder holding ``episodes.json.gz`` and no config. These fail while the settings are read."""
    out = tmp_path / "run"
    rc = main(["eval", "--agent", "semnav", "--episodes", "1", "--quiet", "--set", setting, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and not out.exists()
    assert len(err) == 1 and err[0].startswith("semnav: error: ") and setting.split("=")[0] in err[0]


def test_the_parse_refuses_before_the_cli_touches_anything() -> None:
    """What cmd_eval relies on: the run config is read (and refused) before houses, episodes or folders."""
    with pytest.raises(SemNavError):
        _run("agent.scorer.base_url=http://x/v1", "agent.lsp.success_cost=.nan")


# --------------------------------------------------------------------------- stored credentials
def test_stored_configs_carry_no_url_credentials() -> None:
    """Issue 13 item 7: before, ``config.json`` held ``http://user:secret@host/v1`` in clear."""
    cfg = _run("agent.scorer.name=openai", "agent.scorer.base_url=http://user:secret@host:8000/v1",
               "agent.openai.base_url=https://token@[::1]/v1?x=1")
    cfg = dataclasses.replace(cfg, agents={"vlm": {"variant": "semnav",
                                                    "set": {"scorer.base_url": "http://u:p@ss@other/v1"}}})
    stored = json.dumps(to_dict(cfg))
    assert "secret" not in stored and "token" not in stored and "u:p" not in stored and "ss@" not in stored
    data = json.loads(stored)
    assert data["agent"]["scorer"]["base_url"] == "http://host:8000/v1"
    assert data["agent"]["openai"]["base_url"] == "https://[::1]/v1?x=1"
    assert data["agents"]["vlm"]["set"]["scorer.base_url"] == "http://other/v1"
    assert data["sim"] == to_dict(SimConfig())  # everything else as before
    # a Choice (a built agent config) too, and the credentials stay where they are needed
    built = from_mapping(SemNavConfig, {"scorer": {"name": "openai", "base_url": "http://user:secret@h/v1"}}, "agent")
    assert isinstance(built.scorer, Choice) and built.scorer.config.base_url == "http://user:secret@h/v1"
    assert to_dict(built)["scorer"]["base_url"] == "http://h/v1"
    assert to_dict(built, redact=False)["scorer"]["base_url"] == "http://user:secret@h/v1"


# ------------------------------------------------------------------------------ property test
_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.just(10**400), st.floats(allow_nan=True, allow_infinity=True),
              st.floats(-5.0, 5.0), st.integers(-3, 600), st.text(max_size=8),
              st.sampled_from(["nan", "inf", "-1e999", "1e3", "0x10", "true", "3", "0.5", "lsp", "openai", "auto"])),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=5,
)


@st.composite
def _mappings(draw: st.DrawFn) -> tuple[type, str, dict[str, Any]]:
    cls, where = draw(st.sampled_from(CLASSES))
    fields = [f for f in dataclasses.fields(cls) if f.init]
    data: dict[str, Any] = {}
    chosen = draw(st.lists(st.sampled_from(fields), max_size=4, unique_by=lambda f: f.name)) if fields else []
    for f in chosen:  # (a config with no fields, such as the ``none`` verifier's, gets only unknown keys)
        spec = f.metadata.get("choice")
        if spec is not None and draw(st.booleans()):
            name = draw(st.sampled_from([*table(spec[0]), "nope"]))
            sub = [g.name for g in dataclasses.fields(lookup(spec[0], name).config_cls)] if name != "nope" else []
            data[f.name] = {"name": name, **draw(st.dictionaries(st.sampled_from([*sub, "bogus"]), _VALUES, max_size=2))}
        else:
            data[f.name] = draw(_VALUES)
    if draw(st.integers(0, 9)) == 0:
        data[draw(st.text(min_size=1, max_size=5))] = draw(_VALUES)
    return cls, where, data


def _floats(value: Any) -> list[float]:
    if isinstance(value, float):
        return [value]
    if isinstance(value, dict):
        return [x for v in value.values() for x in _floats(v)]
    if isinstance(value, list):
        return [x for v in value for x in _floats(v)]
    return []


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mappings())
def test_from_mapping_gives_a_valid_config_or_a_config_error(case: tuple[type, str, dict[str, Any]]) -> None:
    cls, where, data = case
    try:
        cfg = from_mapping(cls, data, where)
    except ConfigError as e:
        assert str(e).startswith(where) or str(e).startswith("unknown config key"), str(e)
        return
    assert isinstance(cfg, cls)
    assert all(math.isfinite(x) for x in _floats(to_dict(cfg, redact=False)))
