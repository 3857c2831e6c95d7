"""Realistic task variants, each one small part with one job, switched by an env keyword that
defaults to off and run identically by the single and the batched env (as realworldrl_suite's
challenges): a digital loop delay (:mod:`.delay`), a load disturbance (:mod:`.disturbance`), an
encoder's quantisation (:mod:`.quantization`), a wearing gear (:mod:`.wear`) and a load friction
(:mod:`.friction`).

Numeric parameters of a variant are a number, or a ``(low, high)`` range drawn uniformly at every
reset from the env's own generator (after the domain randomisation's draws).
"""
