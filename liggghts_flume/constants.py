"""Choices with one home, used across the layers (no project imports).

* ``GRAVITY_M_S2``: standard gravity rounded as the paper's PFC3D runs and LIGGGHTS decks
  use it (9.81 m/s^2).
* ``SHAPES``: the two stone representations, clumps (multisphere) and spheres.
* ``MAX_DAMPING_RATIO``: the largest normal damping ratio a calibration sweeps, 0.685 --
  LIGGGHTS' ``hooke`` needs an input restitution above 0.05, i.e. a damping ratio below 0.690
  (Eq. 19).
* ``MAX_SPHERES_PER_CLUMP``: the finest clump resolution any verb accepts (run, stones,
  calibrate, the packer): 200 spheres a template.  One bound for every verb, so a clump
  ``flume stones`` shows is one ``flume run`` can run; the paper's clumps have 12, the
  criticism tried 24, and the packing time grows about linearly beyond.
* ``MAX_SEED``: the largest random seed of a cluster (the seeds LIGGGHTS is given derive from it
  and must fit a signed 32-bit integer); one bound for run, stones and sweeps.
* ``MAX_RUN_S``, ``MAX_FORCE_RATE_HZ``: the longest flume run (s after the door opens) and the
  finest force series (Hz) a RunControl allows; the pad settings are bounded by the same.
"""

GRAVITY_M_S2 = 9.81
SHAPES = ("clumps", "spheres")
MAX_DAMPING_RATIO = 0.685
MAX_SPHERES_PER_CLUMP = 200
MAX_RUN_S = 60.0
MAX_FORCE_RATE_HZ = 1e6
MAX_SEED = 2**31 - 1
