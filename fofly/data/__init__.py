"""Package data that every layer may read (no imports from fofly): :mod:`.shi2020`."""
