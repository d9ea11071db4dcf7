"""Post-processing of finished runs: it reads run directories and never starts LIGGGHTS.

Three rooms, each a layer of the import-linter contract in ``pyproject.toml`` (the test
``tests/test_layers.py`` checks that every module here is in one of them):

* **reading** -- a run directory and what it holds (``run``: the typed run record;
  ``readers``: LIGGGHTS dumps; ``pad_response`` and ``sensor``: the pad model and its
  reading), the lab's tables (``measured``), the heap's angle (``repose``) and a sweep's
  table (``sweep_table``).  Low in the layers: ``liggghts_flume.models`` and the experiments
  read through it.
* **analysis** -- numbers made of those readings: a run's summary, its mechanisms and design
  loads, the statics after the flow, the heap's measuring methods, exports, campaign
  comparisons, the stones' shape table and the travel modes.
* **figures** -- plots, renders and the reports built of them.
"""
