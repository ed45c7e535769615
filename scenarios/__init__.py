"""The shipped scenario and study files, installed as scotch_yoke_sim.scenarios (data only)."""
