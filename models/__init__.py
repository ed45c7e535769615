"""The MJCF model, installed as scotch_yoke_sim.models (data only; see scotch_yoke_sim.model.resources)."""
