"""A training progress bar drawn with tqdm, a dependency of the package.

Stable-Baselines3's own ``progress_bar=True`` needs ``rich`` besides tqdm, which the package does
not install; this callback needs nothing more.
"""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm


class ProgressBar(BaseCallback):
    """Show env steps done out of the budget while a model learns.

    :param description: the bar's label.
    """

    def __init__(self, description: str = "train") -> None:
        super().__init__()
        self.description = description
        self._bar: tqdm | None = None

    def _on_training_start(self) -> None:
        # A resumed run's bar starts at its checkpoint's step, out of the whole budget.
        total, done = self.locals["total_timesteps"], self.model.num_timesteps
        self._bar = tqdm(total=total, initial=done, desc=self.description, unit="step", dynamic_ncols=True)

    def _on_step(self) -> bool:
        if self._bar is not None:
            self._bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.close()

    def close(self) -> None:
        """Close the bar (a run that ends early closes it before saying why, not after)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
