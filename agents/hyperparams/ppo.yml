# rl-zoo3 format, keyed by env id:
#   python -m rl_zoo3.train --algo ppo --env GullLanding-v0 --gym-packages gull_env \
#       --conf-file agents/hyperparams/ppo.yml
GullLanding-v0:
  env_wrapper:
    - gymnasium.wrappers.RescaleAction:
        min_action: -1.0
        max_action: 1.0
    - agents.wrappers.ScaledObservation
  env_kwargs:
    init_speed_frac: 0.10
    init_height_m: 0.2
    init_path_angle_rad: 0.05235987755982988
    wind_random_mps: 1.5
    turbulence: light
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
