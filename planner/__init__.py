"""Learning that needs an environment: AHC refinement, common-SRU verification, SOS synthesis,
and sweeps of seeded tests over any ``concurrent.futures.Executor``."""
