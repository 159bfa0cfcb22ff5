"""Learned navigators: the functional environment, the training fitness, evolution strategies.

``env`` (public as ``bugjax.env``) is the sweep's episode with the controller taken out;
``evaluate`` runs network policies through it, a population at a time; ``train`` evolves them
with evosax (``bugjax train CONFIG``, configs read by ``config``); ``fitness`` is the score.
"""
