"""One run = one MCAP file: written by `writer`, read back by `reader`."""
