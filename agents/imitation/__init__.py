"""``ampc``: an approximate MPC, learned by imitating ``nmpc`` with DAgger (Ross et al., AISTATS 2011).

The learned policy is ``nmpc`` with its planner replaced by a network: the same estimator of the
actuator's output ``u_hat`` (the nominal backlash followed through the commands given) and of the
input disturbance ``d`` (offset-free), the same inverse of the nominal backlash from the planned
output to the command ``v``; where ``nmpc`` solves its horizon's least squares each period, the
network maps ``(x, y_r, y_r', ..., y_r^(n), u_hat, d)`` to the plan's first output ``u_d``. So it
knows what ``nmpc`` knows, the nominal model, and no more; it is told the commands in flight
through ``u_hat``, which a feed-forward agent on one observation cannot see.

Training (:func:`agents.imitation.dagger.train_ampc`): round 0 rolls ``nmpc`` out on the ``Randomized`` task and records, each
period, the features and the planner's first output; each later round rolls the current network
out (a share ``beta`` of the rows' periods left to the teacher), with ``nmpc`` shadowing it on the
same states (its estimator fed the commands actually given), and adds those labels; the network is
fitted again on everything gathered. Every round's network is scored on the validation list and
the best one is kept, as the other agents' model selection does. No out-of-distribution split is
used anywhere.

A model folder holds ``network.npz`` (the weights, the features' and output's scaling) and
``metadata.json``; :func:`agents.imitation.policy.load_ampc` makes the policy for any env of the task.

The package's modules: :mod:`~agents.imitation.network` (the network and its fit),
:mod:`~agents.imitation.policy` (the policy and its model folder), :mod:`~agents.imitation.dagger`
(the training).
"""
