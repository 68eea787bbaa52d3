"""Studies beyond one design, each a library function from plain objects to a result: the
measured incremental gain of a closed loop, the disturbance sweep, and the price of a pole
region (designs that fit a sampling time)."""
