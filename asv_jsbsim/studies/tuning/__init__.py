"""Tuning study beyond the paper: ωc × ωo (and ρ∞ × κ) on both plants, with delay margins."""
