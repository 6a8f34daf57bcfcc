"""The shipped parameter sets (TOML). ``paper.toml`` is the paper's Tables I-IV."""
