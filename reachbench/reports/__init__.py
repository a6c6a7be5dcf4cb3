"""Reports: figures, summary tables and claim verdicts rendered from run logs."""
