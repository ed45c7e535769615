"""Design studies built on the batched sweep path (issue 10)."""
