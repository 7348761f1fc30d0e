"""Linear models at operating points: scaling, modes, reduction, families, frequency and spectral analysis."""
