"""The results directory: which runs are done, running, failed or corrupt, the snapshots
runs resume from, and the reference logs kept in the repository's history."""
