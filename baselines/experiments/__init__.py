"""Experiments that drive the controllers: the paper's reproduction, the robustness studies, and the
closed-loop runs and output folders they share."""
