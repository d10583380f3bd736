env: torchrl_elm/ObjectSorting-v0
env_kwargs:
  n_classes: 6
eval_env_kwargs: {}
env_wrappers: []
preset: none
from_pixels: false
obs_key: null
image_size: 32
grayscale: false
blur_sigma: null
frame_stack: 1
discretize: null
model: dqn
model_kwargs:
  channels:
  - 32
  - 64
  kernel_sizes:
  - 5
  - 3
  strides:
  - 2
  - 2
  hidden:
  - 256
standardize: null
encoder_fit_frames: 4000
ridge: 0.001
prior: false
gamma: 0.0
double_dqn: true
advantage_learning: 0.0
n_steps: 1
loss_mode: fitted_q
bellman_iterations: 10
bellman_tol: null
decay: 0.99
solve_sample_size: null
lr: 0.001
batch_size: 64
updates_per_batch: 12
target_update_interval: 250
target_tau: null
max_grad_norm: 10.0
td_loss: l2
frames: 30000
frames_per_batch: 200
num_envs: 20
collectors: 1
init_random_frames: 2000
buffer_size: 50000
replay_storage: memory
replay_dir: null
eps_start: 1.0
eps_end: 0.05
eps_frames: 3000
eval_interval: 2000
eval_first: 250
eval_episodes: 20
eval_fresh_seeds: true
threshold: null
stop_on_solve: true
stop_streak: 3
seed: 0
device: cpu
logger: csv
wandb_project: null
wandb_entity: null
wandb_group: null
tags:
- hard
out: /tmp/t/sort6_dqn_rgb_s0
progress: false
threads: 1
checkpoint_every: 20
dist_timeout_s: 60.0
