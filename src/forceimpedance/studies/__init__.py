"""Studies over the simulators and the analysis: scenarios, suites and sweep specs (one loader),
metrics, the paper's reproduction, the controller comparison, sweeps, the stability report,
benchmarks."""
