"""Bad input raises ``coopnav.CoopnavError`` with the CLI's message (file:line:col)."""

import re

import pytest

import coopnav
from conftest import ROOT

PAPER = ROOT / "scenarios" / "paper-3uav.toml"


def cli_message(cli, *args):
    done = cli(*args, check=False)
    assert done.returncode == 2, done.stderr
    return done.stderr.strip().removeprefix("coopnav: ")


def test_a_bad_scenario_file_raises_the_cli_message(cli, tmp_path):
    text = PAPER.read_text()
    # The first weight (a number) becomes a string.
    bad_text, count = re.subn(r"(?m)^weight = .*$", 'weight = "heavy"', text, count=1)
    assert count == 1
    bad = tmp_path / "bad.toml"
    bad.write_text(bad_text)
    line = bad_text[: bad_text.index('weight = "heavy"')].count("\n") + 1
    richest = ROOT / "tests/data/paper-richest.toml"
    expected = cli_message(cli, "evaluate", "--scenario", bad, "--design", richest)
    with pytest.raises(coopnav.CoopnavError) as raised:
        coopnav.Scenario.load(bad)
    assert str(raised.value) == expected
    assert str(raised.value).startswith(f"{bad}:{line}:")
    assert raised.value.path == str(bad) and raised.value.line == line
    assert raised.value.column is not None and raised.value.key
    assert isinstance(raised.value, ValueError)
    # The same text given as a string names the label given for it.
    with pytest.raises(coopnav.CoopnavError, match=rf"^mine\.toml:{line}:\d+: "):
        coopnav.Scenario.from_toml(bad_text, path="mine.toml")


def test_a_bad_design_file_raises_the_cli_message(cli, tmp_path):
    design = (ROOT / "tests/data/paper-richest.toml").read_text()
    # UAV 2's GNSS level beyond the catalogue.
    bad_text = design.replace("[3, 3, 3],\n      [3, 3, 3],", "[3, 3, 3],\n      [9, 3, 3],", 1)
    assert bad_text != design
    bad = tmp_path / "design.toml"
    bad.write_text(bad_text)
    expected = cli_message(cli, "evaluate", "--scenario", PAPER, "--design", bad)
    scenario = coopnav.Scenario.load(PAPER)
    with pytest.raises(coopnav.CoopnavError) as raised:
        scenario.evaluate(bad)
    assert str(raised.value) == expected
    assert re.match(rf"{re.escape(str(bad))}:\d+:\d+: ", str(raised.value))


def test_a_missing_file_and_a_wrong_argument_raise():
    with pytest.raises(coopnav.CoopnavError, match="nowhere.toml"):
        coopnav.Scenario.load(ROOT / "nowhere.toml")
    scenario = coopnav.Scenario.load(PAPER)
    with pytest.raises(TypeError, match="coopnav.Design or the path"):
        scenario.evaluate(42)
    with pytest.raises(coopnav.CoopnavError, match="effort"):
        coopnav.run(scenario, effort="enormous")
    with pytest.raises(coopnav.CoopnavError, match="runs"):
        coopnav.simulate(scenario, scenario.richest(), runs=0)


def test_a_design_of_another_scenario_is_refused():
    paper = coopnav.Scenario.load(PAPER)
    square = coopnav.Scenario.load(ROOT / "scenarios/square-4uav.toml")
    with pytest.raises(coopnav.CoopnavError):
        square.evaluate(paper.richest())
