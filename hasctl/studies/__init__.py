"""Studies over designs: evaluation against passive, acceptance, faults, sweeps, robustness, selection, bench, seed."""
