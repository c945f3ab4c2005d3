"""Reports of runs: metrics tables and plots from bags or trajectories, animated GIFs."""
