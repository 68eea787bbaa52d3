"""Studies beyond one design, each a library function from plain objects to a result: the
measured incremental gain of a closed loop, the disturbance sweep, the price of a pole region
(designs that fit a sampling time), γ against the number of scheduling variables, and derived
against hand-written scheduling maps."""
