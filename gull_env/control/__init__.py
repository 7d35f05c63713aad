"""Optimisation of alpha programs flown in the env (open-loop search with foresight)."""
