"""Methods built on the RL algorithms: residual agents on a baseline (:mod:`~agents.methods.residual`),
the simplex supervisor (:mod:`~agents.methods.simplex`) and CAPS's smoothness term (:mod:`~agents.methods.smoothing`)."""
