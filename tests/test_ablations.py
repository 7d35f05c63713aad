"""docs/ablations/*.yml: each is the committed PPO file with the one change docs/agents-v1.md reports."""

from pathlib import Path

import pytest

from agents.hyperparams import load_hyperparams

ROOT = Path(__file__).resolve().parent.parent
#: file -> the GullLanding-v1 keys it changes (docs/agents-v1.md, "Touchdown speed", "Exploration" and after)
CHANGED = {
    "ppo_v1_ent001.yml": {"ent_coef": 0.001},
    "ppo_v1_ent003.yml": {"ent_coef": 0.003},
    "ppo_v1_ent01.yml": {"ent_coef": 0.01},
    "ppo_v1_entlin01.yml": {"ent_coef": "lin_0.01"},
    "ppo_v1_entlin02.yml": {"ent_coef": "lin_0.02"},
    "ppo_v1_gamma999.yml": {"gamma": 0.999},
    "ppo_v1_linlr.yml": {"learning_rate": "lin_3e-4"},
    "ppo_v1_net128.yml": {
        "policy_kwargs": "dict(log_std_init=-1.5, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
    },
    "ppo_v1_net256.yml": {
        "policy_kwargs": "dict(log_std_init=-1.5, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
    },
    "ppo_v1_sde.yml": {"use_sde": True, "sde_sample_freq": 4, "policy_kwargs": None},
    "ppo_v1_speed25.yml": {"env_kwargs": None},
    "ppo_v1_trimwind.yml": {"env_kwargs": None},
}


def test_every_ablation_file_is_listed():
    assert sorted(p.name for p in (ROOT / "docs" / "ablations").glob("*.yml")) == sorted(CHANGED)


@pytest.mark.parametrize("name", sorted(CHANGED))
def test_an_ablation_changes_only_its_keys(name):
    path = ROOT / "docs" / "ablations" / name
    base = load_hyperparams("ppo", None, env_id="GullLanding-v1")
    hp = load_hyperparams("ppo", path, env_id="GullLanding-v1")
    changed = {k for k in set(base) | set(hp) if base.get(k) != hp.get(k)}
    assert changed == set(CHANGED[name])
    for key, value in CHANGED[name].items():
        if value is not None:
            assert hp[key] == value
    v0 = "GullLanding-v0"  # its v0 entry is the committed one
    assert load_hyperparams("ppo", path, env_id=v0) == load_hyperparams("ppo", None, env_id=v0)
