"""The plant and its LPV model: system specifications and settings, expressions, the
nonlinear plant, differential and primal embeddings, scheduling maps (derived and reduced)
and pole regions (the paper's Sections II and IV-C)."""
