"""The restaurant of the authors' large-scale follow-up (ICRA 2025) as an antplan domain.

See ``docs/restaurant.md`` for the model, the follow-up's choices and where ours differ.
"""
