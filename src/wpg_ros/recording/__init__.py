"""Recording: the MCAP writer and reader, the run reader, summaries, plots and progress."""
