"""``Scenario.evaluate`` gives the numbers of ``coopnav evaluate --json``, bit for bit."""

import pytest

import coopnav
from conftest import ROOT, same

DESIGNS = sorted((ROOT / "benches" / "designs").glob("*/*.toml"))


def test_the_bench_designs_are_there():
    assert len(DESIGNS) >= 30
    assert {d.parent.name for d in DESIGNS} >= {"paper-3uav", "grid-12uav", "split-20uav"}


@pytest.fixture(scope="module")
def scenarios():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = coopnav.Scenario.load(ROOT / "scenarios" / f"{name}.toml")
        return cache[name]

    return get


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"{d.parent.name}/{d.stem}")
def test_evaluate_equals_the_cli_json(design, scenarios, cli_json):
    path = ROOT / "scenarios" / f"{design.parent.name}.toml"
    expected = cli_json("evaluate", "--scenario", path, "--design", design, "--json")
    scenario = scenarios(design.parent.name)
    same(scenario.evaluate(design), expected)
    # The same design as an object, as TOML text, and as a string path.
    loaded = coopnav.Design.load(scenario, design)
    same(scenario.evaluate(loaded), expected)
    same(scenario.evaluate(coopnav.Design.from_toml(scenario, design.read_text())), expected)
    same(scenario.evaluate(str(design)), expected)


def test_a_genome_round_trips_and_evaluates_as_its_design(scenarios):
    scenario = scenarios("paper-3uav")
    design = coopnav.Design.load(scenario, ROOT / "benches/designs/paper-3uav/random-2.toml")
    genome = scenario.encode(design)
    bounds = scenario.genome_bounds()
    n, b = scenario.uavs, len(scenario.baselines)
    assert len(genome) == len(bounds) == 3 * n + 1 + b * (3 * n * n - 2 * n + n)
    assert all(0 <= g < b for g, b in zip(genome, bounds))
    assert scenario.decode(genome) == design
    (objectives,), (ratios,) = scenario.evaluate_genomes([genome])
    full = scenario.evaluate(design)
    assert objectives == [
        full["sensor_cost"],
        full["communication_cost"],
        full["computation_complexity"],
    ]
    assert ratios == [b["worst_ratio"] for b in full["baselines"]]


def test_a_genome_out_of_bounds_is_refused(scenarios):
    scenario = scenarios("paper-3uav")
    genome = scenario.encode(scenario.richest())
    genome[0] = scenario.genome_bounds()[0]
    with pytest.raises(coopnav.CoopnavError, match="gene 0 must be from 0 to"):
        scenario.decode(genome)
    with pytest.raises(coopnav.CoopnavError, match="genes, got 3"):
        scenario.decode([0, 0, 0])
