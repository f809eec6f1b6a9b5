"""Scenario validation errors name the key; results are written atomically with a manifest."""

import json

import numpy as np
import pytest

from ejecta.config import ConfigError, StrictModel, load_toml
from ejecta.results import read_manifest, read_table, write_manifest, write_table
from ejecta.seeding import case_rng


class _Demo(StrictModel):
    days: float = 45.0
    preset: str = "paper"


def test_unknown_key_is_named(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("dayz = 3\n")
    with pytest.raises(ConfigError, match="dayz: unknown key"):
        load_toml(f, _Demo)


def test_wrong_value_is_named(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('days = "many"\n')
    with pytest.raises(ConfigError, match="days"):
        load_toml(f, _Demo)


def test_missing_section_and_bad_toml(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[other]\nx=1\n")
    with pytest.raises(ConfigError, match=r"\[environment\]"):
        load_toml(f, _Demo, section="environment")
    f.write_text("x = = 1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(f, _Demo)


def test_table_and_manifest_round_trip(tmp_path):
    write_table({"a": np.arange(3), "b": [True, False, True]}, tmp_path / "t.parquet")
    df = read_table(tmp_path / "t.parquet")
    assert list(df["a"]) == [0, 1, 2]
    write_manifest(tmp_path, seed=7, config=_Demo(), command="test")
    m = read_manifest(tmp_path)
    assert m["seed"] == 7 and m["config"]["preset"] == "paper" and "ejecta_version" in m
    json.dumps(m)
    assert not list(tmp_path.glob(".*.tmp"))


def test_case_streams_do_not_depend_on_order():
    a = [case_rng(11, i).random() for i in range(5)]
    b = [case_rng(11, i).random() for i in reversed(range(5))][::-1]
    assert a == b
    assert len(set(a)) == 5
    with pytest.raises(ValueError, match="seed"):
        case_rng(-1, 0)
