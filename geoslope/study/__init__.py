"""Studies: the YAML config, the runner, the planner, sweeps and the speed chart."""
