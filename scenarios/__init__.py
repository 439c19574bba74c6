"""Built-in scenario files (TOML), shipped as package data of warp_pd.scenarios."""
