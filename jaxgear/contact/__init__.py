"""Tooth contact: the quasi-static loaded tooth contact model (LTCA) and TE/stiffness import."""
