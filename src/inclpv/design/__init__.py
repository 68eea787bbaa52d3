"""LPV controller design: the generalized plant and its scaling, the LMI solvers, the LPV
controller objects and their discretization, polytopic L2-gain synthesis in continuous and
discrete time, analysis and certificates, and the disturbance observer (Section IV)."""
