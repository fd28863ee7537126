"""``coopnav.run`` gives the archive of ``coopnav run``; ``Archive.merge`` the front of
``coopnav merge``."""

import numpy as np
import pytest

import coopnav
from conftest import ROOT, same


def without_timing(text):
    """An archive's text without the line that depends on the clock."""
    return [l for l in text.splitlines() if not l.startswith("elapsed_s = ")]


def solutions_part(text):
    return text[text.index("[[solution]]") :]


@pytest.mark.parametrize(
    "name, seed, effort",
    [("paper-3uav", 3, None), ("square-4uav", 2, "quick"), ("paper-3uav", 5, 0.5)],
)
def test_run_equals_the_cli_archive(name, seed, effort, cli, tmp_path):
    path = ROOT / "scenarios" / f"{name}.toml"
    out = tmp_path / "cli.toml"
    args = ["run", "--scenario", path, "--seed", seed, "--out", out]
    if effort is not None:
        args += ["--effort", effort]
    cli(*args)
    scenario = coopnav.Scenario.load(path)
    archive = coopnav.run(scenario, seed=seed, effort=effort, threads=2)
    expected = out.read_text()
    assert without_timing(archive.to_toml()) == without_timing(expected)
    assert len(without_timing(expected)) == len(expected.splitlines()) - 1
    # The objectives array holds each design's evaluated objectives; the hypervolume is the
    # one [run] records.
    objectives = archive.objectives
    assert objectives.shape == (len(archive), 3) and objectives.dtype == np.float64
    for row, design in zip(objectives, archive.designs):
        e = scenario.evaluate(design)
        keys = ("sensor_cost", "communication_cost", "computation_complexity")
        assert list(row) == [e[k] for k in keys]
    assert archive.hypervolume() == archive.run_info["hypervolume"]
    written = tmp_path / "py.toml"
    archive.to_toml(written)
    assert written.read_text() == archive.to_toml()
    with pytest.raises(coopnav.CoopnavError, match="--force|exists"):
        archive.to_toml(written)


def test_merge_equals_the_cli_merge(cli, tmp_path):
    path = ROOT / "scenarios" / "paper-3uav.toml"
    scenario = coopnav.Scenario.load(path)
    files = []
    archives = []
    for seed in (1, 2):
        archives.append(coopnav.run(scenario, seed=seed, effort="quick"))
        files.append(tmp_path / f"s{seed}.toml")
        archives[-1].to_toml(files[-1])
    merged_file = tmp_path / "m.toml"
    cli("merge", *files, "--out", merged_file, "--scenario", path)
    merged = archives[0].merge(archives[1])
    expected = merged_file.read_text()
    assert solutions_part(merged.to_toml()) == solutions_part(expected)
    assert f"hypervolume = {merged.hypervolume()!r}" in expected
    assert merged.hypervolume() >= max(a.hypervolume() for a in archives)
    # An archive read back from its file is the same front.
    again = coopnav.Archive.load(scenario, merged_file)
    assert (again.objectives == merged.objectives).all()


def test_archives_of_different_scenarios_do_not_merge():
    a = coopnav.run(coopnav.Scenario.load(ROOT / "scenarios/paper-3uav.toml"), effort="quick")
    b = coopnav.run(coopnav.Scenario.load(ROOT / "scenarios/square-4uav.toml"), effort="quick")
    with pytest.raises(coopnav.CoopnavError, match="different scenarios"):
        a.merge(b)


def test_simulate_equals_the_cli_json(cli_json):
    path = ROOT / "scenarios" / "paper-3uav.toml"
    design = ROOT / "tests" / "data" / "paper-richest.toml"
    expected = cli_json(
        "simulate", "--scenario", path, "--design", design, "--runs", 20, "--seed", 4, "--json"
    )
    same(coopnav.simulate(coopnav.Scenario.load(path), design, runs=20, seed=4), expected)
