"""Results recorded before the package moved into subpackages must not change (tests/pins.py)."""

import json

import pins
import pytest

RECORDED = json.loads(pins.PINS_PATH.read_text())


@pytest.mark.parametrize("case", sorted(pins.ENV_CASES))
def test_single_env_episodes_are_bit_identical(case):
    assert pins.single_env_episodes(pins.ENV_CASES[case]) == RECORDED["single_env"][case]


@pytest.mark.parametrize("case", sorted(pins.ENV_CASES))
def test_vector_env_steps_are_bit_identical(case):
    assert pins.vector_env_steps(pins.ENV_CASES[case]) == RECORDED["vector_env"][case]


def test_parallel_vector_env_steps_are_bit_identical():
    assert (
        pins.vector_env_steps(pins.ENV_CASES["windy"], n_envs=300, n_steps=200)
        == RECORDED["vector_env_parallel"]
    )


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_committed_models_give_the_same_actions_on_fixed_observations(algo):
    # the wrapper names stored in the model JSONs must still resolve, or the actions change
    assert pins.model_actions(algo) == RECORDED["model_actions"][algo]


def test_sweep_fit_patterns_and_counts_are_unchanged():
    assert pins.sweep_result() == RECORDED["sweep"]


def test_evaluation_table_is_unchanged():
    assert pins.evaluation_table() == RECORDED["evaluation_md"]
