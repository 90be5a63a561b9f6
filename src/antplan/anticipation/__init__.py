"""Anticipation: the anticipatory cost V_AP, alternate goal states, A.P. planning, preparation."""
