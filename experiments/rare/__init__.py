"""Rare failures of a campaign spec: the estimators in standard normal space (plain Monte Carlo,
subset simulation, cross-entropy importance sampling) with the diagnostics that say when their
intervals cannot be trusted, falsification by CMA-ES, the spec's limit state on the campaign
executors, and the folder an estimate resumes from."""
