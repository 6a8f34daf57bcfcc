"""The output room: typed results of a run, their metrics, figures, report and files.

``results``           :class:`SimResult` (a run in named signals) and ``metrics.json``
``metrics``           generic step-response metrics (Eq. 11), RMS, peak, recovery time
``evaluate``          the per-scenario metrics behind every Section V claim
``figures``           PNG plots of Fig. 4-28 (matplotlib loaded only when a plot is drawn)
``verdict``           what "stable" means, once: bounded and tracking (lost at t)
``report``            the paper run's claims, verdicts and ``report.md``
``trajectory_files``  ``.npz`` / ``.csv`` trajectory files

Output imports the engine and plants rooms, never the studies or the commands.
"""
