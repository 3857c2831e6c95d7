"""Stable-Baselines3 agents on the backlash envs: hyperparameters, training (single runs and seed
grids, residual agents, validation curves), saved model folders and the agents shipped with the
package."""
