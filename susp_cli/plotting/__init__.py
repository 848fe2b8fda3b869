"""Figures: configuration snapshots (:mod:`.snapshot`) and the paper's
rheology figures over results and jamming datasets (:mod:`.results`).
Everything renders with matplotlib's Agg backend (no display needed)."""
