"""Config -> library settings for the pipeline (no Snakemake run)."""

from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate
from snakemake_interface_common.exceptions import WorkflowError

from gridshell import pipeline
from gridshell.mechanics.presets import PRESETS

ROOT = Path(__file__).resolve().parents[2]

CONFIG = {
    "targets": {
        "g": {
            "surface": {"kind": "gaussian"},
            "rods": [10, 26],
            "search": {"fitness": {"nodes_per_cell": 4}},
            "search_by_rods": [
                {
                    "rods": [26],
                    "search": {"fitness": {"nodes_per_cell": 2}, "cmaes": {"max_evaluations": 9}},
                }
            ],
        },
        "h": {"surface": {"kind": "hemisphere", "r_F": 0.4}, "rods": [10]},
    },
    "search": {
        "refine": True,
        "fitness": {"nodes_per_cell": 8, "strain_limit": 0.01},
        "cmaes": {"max_evaluations": 5},
    },
}


def test_rod_count_overrides_merge_after_the_target_overrides():
    assert pipeline.search(CONFIG, "g", 10)["fitness"] == {
        "nodes_per_cell": 4,
        "strain_limit": 0.01,
    }
    big = pipeline.search(CONFIG, "g", 26)
    assert big["fitness"] == {"nodes_per_cell": 2, "strain_limit": 0.01}
    assert big["cmaes"] == {"max_evaluations": 9} and big["refine"] is True
    assert pipeline.search(CONFIG, "h", 10)["fitness"]["nodes_per_cell"] == 8


def test_table2_designs_only_for_paper_targets_with_the_paper_parameters():
    config = dict(CONFIG, run_targets=None)
    assert pipeline.table2_targets(config) == ["g"]  # "h" changes r_F


def test_default_config_lets_cmaes_rank_infeasible_designs():
    """With the schema's defaults CMA-ES must get graded penalties: told +inf for every
    infeasible design, it sees a flat generation and stops after two (the 22-rod Gaussian)."""
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    validate(config, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"))
    for rods in config["targets"]["gaussian"]["rods"]:
        assert pipeline.fitness_settings(pipeline.search(config, "gaussian", rods)).graded is None


SCHEMA_FILE = ROOT / "workflow" / "schemas" / "config.schema.yaml"


def _with_fitness(**fitness) -> dict:
    config = {
        "targets": {
            "h": {"surface": {"kind": "hemisphere"}, "rods": [10]},
            "g": {"surface": {"kind": "gaussian"}, "rods": [10]},
        },
        "search": {"fitness": fitness},
    }
    validate(config, str(SCHEMA_FILE))
    return config


@pytest.mark.parametrize(
    "rod, message",
    [
        ({"preset": "steel"}, "'steel' is not one of"),
        ({"preset": "timber-lath", "width": -0.001}, "less than or equal to the minimum of 0"),
        ({"colour": "red"}, "Additional properties are not allowed"),
    ],
)
def test_the_schema_refuses_unknown_presets_keys_and_negative_dimensions(rod, message):
    with pytest.raises(WorkflowError, match=message):
        _with_fitness(rod=rod)


@pytest.mark.parametrize(
    "fitness, message",
    [
        ({"rod": {"shape": "tube", "radius": 0.005, "wall_thickness": 0.01}}, "wall_thickness"),
        ({"rod": {"preset": "timber-lath", "radius": 0.01}}, "radius: not a dimension"),
        ({"utilisation_limit": 1.0, "rod": {"radius": 0.005}}, "needs a rod with design strengths"),
        (
            {"utilisation_limit": 1.0},
            r"search \(10 rods\)\.fitness\.rod: the rod \(circle d = 20 mm.*cannot carry the "
            r"bending of target 'h': every rod on it bends to at least 2 /m, so its utilisation "
            r"is at least 2",
        ),
    ],
)
def test_bad_rods_are_refused_before_any_job_naming_the_key(fitness, message):
    config = _with_fitness(**fitness)
    with pytest.raises(pipeline.ConfigError, match=r"config key search \(10 rods\)\.fitness"):
        pipeline.check_config(config)
    with pytest.raises(pipeline.ConfigError, match=message):
        pipeline.check_config(config)


def test_the_timber_config_designs_with_the_timber_lath_under_its_utilisation_limit():
    config = yaml.safe_load((ROOT / "config" / "timber.yaml").read_text())
    validate(config, str(SCHEMA_FILE))
    pipeline.check_config(config)
    assert set(pipeline.selected_targets(config)) == {
        "gaussian",
        "hemisphere-lath",
        "gaussian-lath",
    }
    for name in ("hemisphere-lath", "gaussian-lath"):
        fitness = pipeline.fitness_settings(pipeline.search(config, name, 10))
        assert fitness.simulation.section == PRESETS["timber-lath"].section
        assert fitness.utilisation_limit == 1.0


def test_a_lath_search_starts_from_the_round_rods_design_of_the_same_surface():
    config = yaml.safe_load((ROOT / "config" / "timber.yaml").read_text())
    run = pipeline.Run("gaussian-lath", 10, "cmaes", 0)
    assert pipeline.start_design(config, run) == pipeline.Run("gaussian", 10, "cmaes", 0)
    assert pipeline.start_design(config, pipeline.Run("hemisphere-lath", 10, "cmaes", 0)) is None


def _starting_from(name: str, **changes) -> dict:
    config = {
        "targets": {
            "g": {"surface": {"kind": "gaussian"}, "rods": [10]},
            "g2": {
                "surface": {"kind": "gaussian"},
                "rods": [10],
                "search": {"start": {"design_of": name}},
            },
            "e": {"surface": {"kind": "semi-ellipsoid"}, "rods": [10]},
        },
        "search": {},
    }
    for target, spec in changes.items():
        config["targets"][target] |= spec
    validate(config, str(SCHEMA_FILE))
    return config


@pytest.mark.parametrize(
    "name, changes, message",
    [
        ("h", {}, r"'h' must be another target of the study \(run: g, g2, e\)"),
        ("g2", {}, "'g2' must be another target"),
        (
            "g",
            {"g": {"rods": [14]}},
            r"target 'g' must be designed with 10 rods .* it has rods \[14\]",
        ),
        (
            "g",
            {"g": {"optimizers": ["ga"]}},
            r"target 'g' must .* \['cmaes'\]; it has rods \[10\] and optimizers \['ga'\]",
        ),
        ("e", {}, "'e' has other genes than 'g2'"),
        (
            "g",
            {"g": {"search": {"start": {"design_of": "g2"}}}},
            "'g2' starts from a design itself",
        ),
    ],
)
def test_a_start_from_another_design_is_checked_before_any_job(name, changes, message):
    config = _starting_from(name, **changes)
    with pytest.raises(
        pipeline.ConfigError,
        match=r"config key targets\.g2?\.search \(10 rods\)\.start\.design_of: .*" + message,
    ):
        pipeline.check_config(config)
