# rl-zoo3 format, keyed by env id:
#   python -m rl_zoo3.train --algo ppo --env GullLanding-v0 --gym-packages gull_env \
#       --conf-file agents/hyperparams/ppo.yml
GullLanding-v0:
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
    - agents.wrappers.ScaledObservation
  # the *randomized* distribution (no wind): with the windy one (+-1.5 m/s, light Dryden)
  # 40 % of episodes admit no successful landing even with foresight
  # (scripts/landing_feasibility.py), and training on it gave 95 % / 0.036 m in randomized
  # against 98 % / 0.012 m without (seed 0, 3e6 steps)
  env_kwargs:
    init_speed_frac: 0.10
    init_height_m: 0.2
    init_path_angle_rad: 0.05235987755982988
    # training reward: sharper on accuracy and touchdown speed than the env defaults
    reward_weights:
      accuracy: 30.0
      touchdown_speed: 10.0
      success: 20.0
  n_envs: 8
  n_timesteps: !!float 3e6
  policy: MlpPolicy
  n_steps: 512
  batch_size: 512
  gae_lambda: 0.95
  gamma: 0.99
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
