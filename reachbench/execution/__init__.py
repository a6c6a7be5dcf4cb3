"""Running: one run (`single_run`), a suite of runs (`suite_runner`) on local or Ray
executors, checkpoints, the time limit, the progress bar and the time estimates."""
