"""Config -> library settings for the pipeline (no Snakemake run)."""

from pathlib import Path

import yaml
from snakemake.utils import validate

from gridshell import pipeline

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
