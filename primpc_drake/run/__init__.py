"""Running the closed loop: ``run.run_simulation`` (simulation) and ``hardware_run``
(the hand), the run folder (``run_folder``), metrics, plots, the Meshcat replay and the
live view (``live_meshcat``)."""
