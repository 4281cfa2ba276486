"""The study layer: what the runs say about the paper.

The paper's claims and their verdicts, trend words for curves, calibration of free parameters
and the figures. May import every layer below (``model``, ``config``, ``io``, ``sweep``);
nothing from ``cli``.
"""
