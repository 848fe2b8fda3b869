"""Figures: configuration snapshots (:mod:`.snapshot`), the paper's rheology
figures over results and jamming datasets (:mod:`.results`) and the
constitutive model's predictions (:mod:`.model`), all in one style with one
table of axis labels (:mod:`.style`).  Everything renders with matplotlib's
Agg backend (no display needed)."""
