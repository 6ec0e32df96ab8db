"""The application over :mod:`robot`'s simulation library: the paper's three experiments.

- :mod:`~robot.experiments.paper`: every figure quoted from the paper, one table;
- :mod:`~robot.experiments.stages`: the stages the experiments share (seeds, task
  environments, demonstrations, learning, the resolution tree, refinement tests);
- :mod:`~robot.experiments.artefacts`: the writer of an experiment's output folder;
- :mod:`~robot.experiments.experiment1`, :mod:`~robot.experiments.experiment2`,
  :mod:`~robot.experiments.experiment3`: each ``run(config, *, seed, executor, progress)``
  returning a typed result, and ``write(result, out)``;
- :mod:`~robot.experiments.report`: ``reproduce``, ``summary.json`` and ``report.md``.

The readings of the paper each experiment takes, and what was measured for them, are in
``docs/readings/``.
"""
